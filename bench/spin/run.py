"""SPIN 6.5.2 and rolltrack on the same Itai–Rodeh election or loop detection, in one run
(issue 15).

``python -m bench.spin.run [--sizes 3 4 5] [--ids K] [--variant V]`` (``make bench-spin``):
installs SPIN from the distribution's packages if it is missing (``apt-get install -y spin``,
as root), then for every ring size N generates the Promela twin (`bench.spin.promela`),
builds the verifier (``spin -a``, ``gcc -O2 -DCOLLAPSE -DSAFETY``: partial-order reduction
is on by default; hash-compact and bitstate are never used, they are not exhaustive) and
runs its safety search, and runs our checker (`protocol.checker.check`, "at most one
leader" only) on the same model with ``--reduction por``, with and without rotations.

Every run is a child process with a wall-clock cap and a memory cap (SPIN: ``-DMEMLIM``;
ours: ``RLIMIT_AS``). Peak memory is pan's own "total actual memory usage" (hash table,
stack and states) and our child's peak resident set (``VmHWM``: interpreter included).
Seconds are pan's search and our model building plus check; ``setup s`` is what is left out
(``spin -a`` and gcc; our interpreter start and imports). A run that hits a
cap, or a SPIN search that reports itself incomplete (depth truncated, ``Search not
completed`` without an error), is printed as ``incomplete`` and is not a verdict. The ratio
is our seconds over SPIN's at the same N, measured in the same run.

``--model loop [--sizes 3 4 5 6] [--shapes chain ring] [--readings paper fixed] [--delay D]
[--topologies T ...]``: the same table for NOTALOOP loop detection (`bench.spin.loop_promela`'s
twin of ``rolltrack check loop --topology T --changes 0``): "no false loop" where a module is
off every loop (chains), else "a module declares a loop" (rings), both from our model's
property list (`loop_property`).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bench.spin.loop_promela import READINGS, parse_topology, property_of, system_of
from bench.spin.loop_promela import model as loop_model
from bench.spin.loop_promela import promela as loop_promela
from bench.spin.promela import VARIANTS, promela
from protocol.checker import check
from protocol.election import Election
from protocol.network import Network, Startup
from protocol.system import System
from specs.election import election_properties
from specs.election_variants import NoClashBit, WrongHopSize
from specs.loop import truth_of
from specs.toys import ring

__all__ = [
    "Run",
    "ensure_spin",
    "loop_instance",
    "loop_property",
    "ours",
    "ours_loop",
    "ours_model",
    "spin",
    "spin_loop",
    "verdict_of_pan",
]

ROUNDS = 3
"""The round cap of every model here (`Election`'s ``max_rounds``)."""

DEPTH = 100_000
"""pan's ``-m``: the search depth bound (the deepest N = 6 search reaches a few hundred)."""


@dataclass(frozen=True)
class Run:
    """One tool's run on one model."""

    tool: str
    setting: str
    n: int
    states: int | None
    seconds: float
    memory_mb: float
    verdict: str
    build_seconds: float = 0.0
    """Not in ``seconds``: SPIN's ``spin -a`` and gcc; ours, the interpreter and imports."""
    instance: str = ""
    """The model's name where a size alone does not say it (loop detection)."""


def ensure_spin(*, install: bool = True) -> str | None:
    """The path of ``spin``, installing the Debian package first if allowed and possible."""
    found = shutil.which("spin")
    if found or not install:
        return found
    if shutil.which("apt-get") is None or os.geteuid() != 0:
        return None
    env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    install_spin = ["apt-get", "install", "-y", "spin"]
    if subprocess.run(install_spin, capture_output=True, env=env, check=False).returncode:
        # The package lists may be missing (a fresh container): fetch them once and retry.
        subprocess.run(["apt-get", "update"], capture_output=True, env=env, check=False)
        subprocess.run(install_spin, capture_output=True, env=env, check=False)
    return shutil.which("spin")


def _run_child(
    command: list[str], *, cwd: Path | None, seconds: float
) -> tuple[str, float, float, bool]:
    """Run ``command``: (output, wall seconds, peak resident MB, finished within the cap).

    The child is reaped with ``os.wait4`` so that the peak memory is its own (``RUSAGE_CHILDREN``
    is a maximum over every child so far)."""
    start = time.perf_counter()
    with tempfile.TemporaryFile(mode="w+") as sink:
        child = subprocess.Popen(
            command,
            cwd=cwd,
            stdout=sink,
            stderr=subprocess.STDOUT,
            text=True,
        )
        finished = True
        deadline = start + seconds
        while True:
            pid, status, usage = os.wait4(child.pid, os.WNOHANG)
            if pid:
                break
            if time.perf_counter() > deadline:
                child.kill()
                pid, status, usage = os.wait4(child.pid, 0)
                finished = False
                break
            time.sleep(0.01)
        child.returncode = os.waitstatus_to_exitcode(status)
        wall = time.perf_counter() - start
        sink.seek(0)
        out = sink.read()
    return out, wall, usage.ru_maxrss / 1024, finished


def verdict_of_pan(
    output: str, *, mark: str = "(leaders<=1)", found: str = "violated", clean: str = "holds"
) -> str:
    """``clean``, ``found`` or ``incomplete: why`` from pan's report of a safety search.

    ``found`` is the verdict when the property's assertion (its text contains ``mark``)
    failed, ``clean`` when the search ended with no error: for an `always` property
    ``violated`` and ``holds``; for a `sometimes` one asserted negated, ``witnessed`` and
    ``violated``. Any other assertion (a full channel) makes the run incomplete."""
    failed = [x for x in output.splitlines() if "assertion violated" in x]
    if failed and mark in failed[0]:
        return found
    if failed:
        return f"incomplete: {failed[0].strip()}"  # a full channel: the capacity argument broke
    for sign, why in (
        ("max search depth too small", "depth truncated"),
        ("reached -DMEMLIM bound", "memory cap"),
        ("out of memory", "memory cap"),
    ):
        if sign in output:
            return f"incomplete: {why}"
    match = re.search(r"errors: (\d+)", output)
    if match is None:
        return "incomplete: no report"
    if int(match.group(1)) != 0 or "Search not completed" in output:
        return "incomplete: search not completed"
    return clean


def spin(
    n: int,
    k: int,
    variant: str = "correct",
    *,
    seconds: float = 300,
    memory_mb: int = 4096,
    workdir: Path | None = None,
    optimise: str = "-O2",
    reduce: bool = True,
) -> Run:
    """Generate, build and run SPIN's exhaustive safety search on the twin of N, K, variant.

    ``optimise`` is gcc's level: ``-O2`` for timing, ``-O0`` builds in a sixth of the time
    (for a test that only wants the verdict). ``reduce=False`` builds with ``-DNOREDUCE``:
    SPIN without its partial-order reduction."""
    hash_bits = min(16 + 2 * (n - 2), 26)
    text = promela(n, k, variant, rounds=ROUNDS)
    pan = _pan(
        text,
        "election",
        hash_bits=hash_bits,
        depth=DEPTH,
        seconds=seconds,
        memory_mb=memory_mb,
        workdir=workdir,
        optimise=optimise,
        reduce=reduce,
    )
    return pan.run(n, reduce, seconds, verdict_of_pan)


@dataclass(frozen=True)
class _PanRun:
    """What one pan search printed, and how long and how large it ran."""

    out: str
    wall: float
    peak: float
    finished: bool
    built: float

    def run(
        self,
        n: int,
        reduce: bool,
        seconds: float,
        verdict: Callable[[str], str],
        instance: str = "",
    ) -> Run:
        """The `Run` row: states stored (or reached, if cut short), pan's memory, verdict."""
        out = self.out
        stored = re.search(r"(\d+) states, stored", out)
        progress = re.findall(r"States=\s*([\d.e+]+)", out)  # a search cut short: how far
        used = re.search(r"([\d.]+)\s+total actual memory usage", out)
        peak = float(used.group(1)) if used else self.peak  # pan's own account, else the child's
        return Run(
            "SPIN 6.5.2",
            "POR + COLLAPSE" if reduce else "COLLAPSE, no POR",
            n,
            int(stored.group(1)) if stored else int(float(progress[-1])) if progress else None,
            self.wall,
            peak,
            verdict(out) if self.finished else f"incomplete: over {seconds:.0f} s",
            self.built,
            instance,
        )


def _pan(
    text: str,
    name: str,
    *,
    hash_bits: int,
    depth: int,
    seconds: float,
    memory_mb: int,
    workdir: Path | None,
    optimise: str,
    reduce: bool,
    options: tuple[str, ...] = (),
) -> _PanRun:
    """Write ``text`` as ``name.pml``, build pan (``spin -a``, gcc ``-DCOLLAPSE -DSAFETY``) and
    run its exhaustive search under the caps; ``options`` go to ``spin -a``."""
    with tempfile.TemporaryDirectory(prefix="rolltrack-spin-") as scratch:
        where = workdir or Path(scratch)
        where.mkdir(parents=True, exist_ok=True)
        (where / f"{name}.pml").write_text(text)
        start = time.perf_counter()
        translate = ["spin", "-a", *options, f"{name}.pml"]
        subprocess.run(translate, cwd=where, check=True, capture_output=True)
        build = ["gcc", optimise, "-DCOLLAPSE", "-DSAFETY", f"-DMEMLIM={memory_mb}"]
        build += [] if reduce else ["-DNOREDUCE"]
        subprocess.run([*build, "-o", "pan", "pan.c"], cwd=where, check=True, capture_output=True)
        built = time.perf_counter() - start
        search = ["./pan", "-E", "-n", f"-m{depth}", f"-w{hash_bits}"]
        out, wall, peak, finished = _run_child(search, cwd=where, seconds=seconds)
    return _PanRun(out, wall, peak, finished, built)


def ours_model(n: int, k: int, variant: str = "correct", *, interleaved: bool = False) -> System:
    """Our model of the twin: `Election` capped at `ROUNDS` rounds, hops saturating at N+2."""
    if variant not in VARIANTS:
        raise ValueError(f"unknown variant {variant!r} (have: {', '.join(VARIANTS)})")
    automaton: Election
    if variant == "no-clash-bit":
        automaton = NoClashBit(size=n, ids=k, max_rounds=ROUNDS, hop_limit=n + 2)
    elif variant.startswith("hop-size"):
        offset = 1 if variant.endswith("plus-one") else -1
        automaton = WrongHopSize(offset=offset, size=n, ids=k, max_rounds=ROUNDS, hop_limit=n + 2)
    else:
        automaton = Election(size=n, ids=k, max_rounds=ROUNDS, hop_limit=n + 2)
    startup = Startup.INTERLEAVED if interleaved else Startup.TOGETHER
    # From N = 7 the channels hold more than 65,535 distinct contents: 32-bit slots.
    wide = n >= 7
    return System(ring(n), automaton, network=Network(), ticks=False, startup=startup, wide=wide)


def _ours_child(n: int, k: int, variant: str, symmetry: bool, reduction: str) -> None:
    """In the child: check "at most one leader" and print states, seconds, verdict as JSON."""
    start = time.perf_counter()
    system = ours_model(n, k, variant)
    props = [p for p in election_properties() if p.name == "at most one leader"]
    result = check(system, props, symmetry=symmetry, reduction=reduction)
    seconds = time.perf_counter() - start
    status = result.discoveries["at most one leader"].status
    report = {"states": result.states, "seconds": seconds, "verdict": str(status)}
    core = None if result.exploration is None else result.exploration.core
    print(json.dumps({**report, "peak_mb": _own_peak_mb(), "core": core}))


def _own_peak_mb() -> float:
    """This process's peak resident memory since its exec (``VmHWM``; ``ru_maxrss`` would
    include the parent's size at fork)."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def ours(
    n: int,
    k: int,
    variant: str = "correct",
    *,
    symmetry: bool,
    reduction: str = "por",
    seconds: float = 300,
    memory_mb: int = 4096,
) -> Run:
    """Our checker on the same model, in a child process under the same caps."""
    sym = "1" if symmetry else "0"
    command = [sys.executable, "-m", "bench.spin.run", "--child", str(n), str(k), variant]
    command += [sym, reduction, str(memory_mb)]
    setting = ("rotations + " if symmetry else "") + reduction
    return _ours_run(command, setting, n, seconds)


def _ours_run(command: list[str], setting: str, n: int, seconds: float, instance: str = "") -> Run:
    """Run one of our children (``--child``/``--child-loop``) and read its JSON report."""
    out, wall, peak, finished = _run_child(command, cwd=None, seconds=seconds)
    lines = [x for x in out.splitlines() if x.startswith("{")]
    if not finished or not lines:
        why = f"over {seconds:.0f} s" if not finished else out.strip().splitlines()[-1:]
        return Run("rolltrack", setting, n, None, wall, peak, f"incomplete: {why}", 0, instance)
    report = json.loads(lines[-1])
    verdict = report["verdict"].rsplit(".", 1)[-1].lower()
    checked = float(report["seconds"])  # building the model and checking it
    peak = float(report["peak_mb"])
    states = report["states"]
    if report.get("core") == "numpy":
        setting += ", numpy core"
    return Run("rolltrack", setting, n, states, checked, peak, verdict, wall - checked, instance)


# -- loop detection ------------------------------------------------------------------------------
LOOP_DEPTH = 1_000_000
"""pan's ``-m`` for loop detection: time only moves forward, so the depth-first path is long
(the N = 6, D = 2 chain's search reaches 9,616, the N = 8 one 121,392: a tenth of this)."""

VERDICTS = {"no-false-loop": ("violated", "holds"), "declares-loop": ("witnessed", "violated")}
"""Per twin property: our verdict when pan's assertion fails, and when the search is clean
(`sometimes` is asserted negated: its failure is the witness)."""


def loop_instance(topology: str, reading: str, delay: int, prop: str) -> str:
    """How a loop-detection row names its model (``topology`` as given: ``chain:3``...)."""
    return f"{topology} {reading} D={delay} {prop}"


def spin_loop(
    topology: str,
    reading: str = "paper",
    prop: str | None = "no-false-loop",
    *,
    delay: int = 1,
    seconds: float = 300,
    memory_mb: int = 4096,
    workdir: Path | None = None,
    optimise: str = "-O2",
    reduce: bool = True,
    mutation: str | None = None,
    capacity: int | None = None,
    numbers: int = 2,
    memory: int = 1,
) -> Run:
    """SPIN's exhaustive safety search on the loop twin (`bench.spin.loop_promela`) of our
    ``loop`` model of ``topology`` (``ring:N``, ``chain:N`` or a topology text; no changes),
    ``reading``, deadline ``delay``, asserting
    ``prop`` (None: nothing, the whole state space). ``mutation`` builds a deliberately wrong
    twin (`bench.spin.loop_promela.MUTATIONS`); ``numbers`` and ``memory`` are ``R`` and how
    many numbers a module remembers."""
    built = loop_model(
        parse_topology(topology), reading, delay=delay, numbers=numbers, memory=memory
    )
    system = system_of(built)
    text = loop_promela(system, prop, capacity=capacity, mutation=mutation)
    pan = _pan(
        text,
        "loop",
        hash_bits=min(16 + 2 * (system.n - 2), 24),  # 2^24 slots: beyond what n <= 8 stores
        depth=LOOP_DEPTH,
        seconds=seconds,
        memory_mb=memory_mb,
        workdir=workdir,
        optimise=optimise,
        reduce=reduce,
        # With no property nothing reads isInLoop, and spin would hide a variable that is only
        # written from the state (-o2 keeps it): the whole state space is then ours.
        options=("-o2",) if prop is None else (),
    )
    found, clean = VERDICTS.get(prop or "", ("violated", "holds"))

    def verdict(out: str) -> str:
        return verdict_of_pan(out, mark="isInLoop[", found=found, clean=clean)

    name = loop_instance(topology, reading, delay, prop or "none")
    return pan.run(system.n, reduce, seconds, verdict, name)


def _ours_loop_child(
    topology: str, reading: str, delay: int, prop: str, *, symmetry: bool, reduction: str
) -> None:
    """In the child: check one loop property ("none": no property) and print a JSON report."""
    start = time.perf_counter()
    built = loop_model(parse_topology(topology), reading, delay=delay)
    props = [] if prop == "none" else [property_of(built, prop)]
    result = check(built.system, props, symmetry=symmetry, reduction=reduction)
    seconds = time.perf_counter() - start
    status = str(result.discoveries[props[0].name].status) if props else "complete"
    report = {"states": result.states, "seconds": seconds, "verdict": status}
    print(json.dumps({**report, "peak_mb": _own_peak_mb()}))


def ours_loop(
    topology: str,
    reading: str = "paper",
    prop: str | None = "no-false-loop",
    *,
    delay: int = 1,
    symmetry: bool,
    reduction: str = "por",
    seconds: float = 300,
    memory_mb: int = 4096,
) -> Run:
    """Our checker on the loop model the twin copies, in a child process under the same caps."""
    command = [sys.executable, "-m", "bench.spin.run", "--child-loop", topology, reading]
    command += [str(delay), prop or "none", "1" if symmetry else "0", reduction, str(memory_mb)]
    setting = ("rotations + " if symmetry else "") + reduction
    name = loop_instance(topology, reading, delay, prop or "none")
    return _ours_run(command, setting, parse_topology(topology).modules, seconds, name)


def loop_property(topology: str) -> str:
    """The property a loop row checks: "no false loop" where some module is off every loop
    (a chain), else "a module declares a loop" (the first holds trivially there)."""
    in_loop = truth_of(parse_topology(topology)).in_loop
    return "declares-loop" if all(in_loop) else "no-false-loop"


def _loop_table(opts: argparse.Namespace, caps: dict[str, Any]) -> None:
    """The loop-detection rows: per model and reading, SPIN then ours twice."""
    print(
        f"NOTALOOP loop detection, oracle types, no topology changes, D={opts.delay}, G and T "
        f"at their smallest correct values; no false loop, or where every module is on the "
        f"loop, a module declares a loop; caps {opts.seconds:.0f} s, {opts.memory} MB per run"
    )
    print("| tool | setting | model | states | seconds | setup s | peak MB | verdict | ours/SPIN |")
    print("|---|---|---|---|---|---|---|---|---|")
    models = opts.topologies or [f"{s}:{n}" for n in opts.sizes for s in opts.shapes]
    for topology in models:
        prop = loop_property(topology)
        for reading in opts.readings:
            where = {"delay": opts.delay, **caps}
            base = spin_loop(topology, reading, prop, **where)
            print(_row(base, None), flush=True)
            complete = not base.verdict.startswith("incomplete")
            for symmetry in (False, True):
                run = ours_loop(topology, reading, prop, symmetry=symmetry, **where)
                print(_row(run, base if complete else None), flush=True)


def _row(run: Run, base: Run | None) -> str:
    states = f"{run.states:,}" if run.states is not None else "-"
    states = f">= {states}" if run.verdict.startswith("incomplete") and run.states else states
    ratio = f"{run.seconds / max(base.seconds, 1e-3):.2f}" if base is not None else ""
    built = f"{run.build_seconds:.1f}" if run.build_seconds else ""
    return (
        f"| {run.tool} | {run.setting} | {run.instance or run.n} | {states} "
        f"| {run.seconds:.2f} | {built} "
        f"| {run.memory_mb:,.0f} | {run.verdict} | {ratio} |"
    )


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if args[:1] == ["--child"]:
        n, k, variant, sym, reduction, memory_mb = args[1:7]
        cap = int(memory_mb) * 1024 * 1024
        resource.setrlimit(resource.RLIMIT_AS, (cap, cap))  # ours' memory cap
        _ours_child(int(n), int(k), variant, sym == "1", reduction)
        return 0
    if args[:1] == ["--child-loop"]:
        topology, reading, delay, prop, sym, reduction, memory_mb = args[1:8]
        cap = int(memory_mb) * 1024 * 1024
        resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
        _ours_loop_child(
            topology, reading, int(delay), prop, symmetry=sym == "1", reduction=reduction
        )
        return 0
    parser = argparse.ArgumentParser(prog="python -m bench.spin.run", description=__doc__)
    parser.add_argument("--model", default="election", choices=("election", "loop"))
    parser.add_argument("--sizes", type=int, nargs="+", metavar="N", help="default 3 4 5 | 3..6")
    parser.add_argument("--ids", type=int, metavar="K", help="ids drawn from 1..K (default N)")
    parser.add_argument("--variant", default="correct", choices=VARIANTS, help="election's")
    parser.add_argument("--shapes", nargs="+", default=["chain", "ring"], choices=("chain", "ring"))
    parser.add_argument("--readings", nargs="+", default=["paper", "fixed"], choices=READINGS)
    parser.add_argument(
        "--topologies", nargs="+", metavar="T", help="loop: these instead (ring:N, chain:N, text)"
    )
    parser.add_argument("--delay", type=int, default=2, metavar="D", help="loop's deadline")
    parser.add_argument("--seconds", type=float, default=300, help="wall cap per run")
    parser.add_argument("--memory", type=int, default=4096, metavar="MB", help="cap per run")
    opts = parser.parse_args(args)
    if ensure_spin() is None:
        print("spin: SPIN is not installed and cannot be (apt-get install -y spin): skipped")
        return 0
    caps: dict[str, Any] = {"seconds": opts.seconds, "memory_mb": opts.memory}
    if opts.model == "loop":
        opts.sizes = opts.sizes or [3, 4, 5, 6]
        _loop_table(opts, caps)
        return 0
    opts.sizes = opts.sizes or [3, 4, 5]
    print(
        f"Itai-Rodeh election, {opts.variant}, ids 1..{opts.ids or 'N'}, rounds capped at "
        f"{ROUNDS}, FIFO, property: at most one leader; caps {opts.seconds:.0f} s, "
        f"{opts.memory} MB per run"
    )
    print("| tool | setting | N | states | seconds | setup s | peak MB | verdict | ours/SPIN |")
    print("|---|---|---|---|---|---|---|---|---|")
    for n in opts.sizes:
        k = opts.ids or n
        finished = []
        for reduce in (True, False):
            run = spin(n, k, opts.variant, reduce=reduce, **caps)
            print(_row(run, None), flush=True)
            if not run.verdict.startswith("incomplete"):
                finished.append(run)
        best = min(finished, key=lambda r: r.seconds, default=None)
        for symmetry, reduction in OURS_SETTINGS:
            run = ours(n, k, opts.variant, symmetry=symmetry, reduction=reduction, **caps)
            print(_row(run, best), flush=True)
    return 0


OURS_SETTINGS = ((False, "none"), (False, "por"), (True, "por"))
"""Our settings in the election table: no reduction (the numpy core expands it), the general
reduction, rotations with it. Each row's ratio is against the faster of SPIN's two searches
(with and without its reduction) that finished."""


if __name__ == "__main__":
    raise SystemExit(main())
