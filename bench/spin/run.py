"""SPIN 6.5.2 and rolltrack on the same Itai–Rodeh election, in one run (issue 15).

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
from dataclasses import dataclass
from pathlib import Path

from bench.spin.promela import VARIANTS, promela
from protocol.checker import check
from protocol.election import Election
from protocol.network import Network, Startup
from protocol.system import System
from specs.election import election_properties
from specs.election_variants import NoClashBit, WrongHopSize
from specs.toys import ring

__all__ = ["Run", "ensure_spin", "ours", "ours_model", "spin", "verdict_of_pan"]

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


def verdict_of_pan(output: str) -> str:
    """``holds``, ``violated`` or ``incomplete: why`` from pan's report of a safety search."""
    if "assertion violated (leaders<=1)" in output:
        return "violated"
    if "assertion violated" in output:
        line = next(x for x in output.splitlines() if "assertion violated" in x)
        return f"incomplete: {line.strip()}"  # a full channel: the capacity argument broke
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
    return "holds"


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
    with tempfile.TemporaryDirectory(prefix="rolltrack-spin-") as scratch:
        where = workdir or Path(scratch)
        where.mkdir(parents=True, exist_ok=True)
        (where / "election.pml").write_text(promela(n, k, variant, rounds=ROUNDS))
        start = time.perf_counter()
        subprocess.run(["spin", "-a", "election.pml"], cwd=where, check=True, capture_output=True)
        build = ["gcc", optimise, "-DCOLLAPSE", "-DSAFETY", f"-DMEMLIM={memory_mb}"]
        build += [] if reduce else ["-DNOREDUCE"]
        subprocess.run([*build, "-o", "pan", "pan.c"], cwd=where, check=True, capture_output=True)
        built = time.perf_counter() - start
        hash_bits = min(16 + 2 * (n - 2), 26)
        search = ["./pan", "-E", "-n", f"-m{DEPTH}", f"-w{hash_bits}"]
        out, wall, peak, finished = _run_child(search, cwd=where, seconds=seconds)
    stored = re.search(r"(\d+) states, stored", out)
    progress = re.findall(r"States=\s*([\d.e+]+)", out)  # a search cut short: how far it got
    used = re.search(r"([\d.]+)\s+total actual memory usage", out)
    peak = float(used.group(1)) if used else peak  # pan's own account, else the child's peak
    verdict = verdict_of_pan(out) if finished else f"incomplete: over {seconds:.0f} s"
    return Run(
        "SPIN 6.5.2",
        "POR + COLLAPSE" if reduce else "COLLAPSE, no POR",
        n,
        int(stored.group(1)) if stored else int(float(progress[-1])) if progress else None,
        wall,
        peak,
        verdict,
        built,
    )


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
    return System(ring(n), automaton, network=Network(), ticks=False, startup=startup)


def _ours_child(n: int, k: int, variant: str, symmetry: bool, reduction: str) -> None:
    """In the child: check "at most one leader" and print states, seconds, verdict as JSON."""
    start = time.perf_counter()
    system = ours_model(n, k, variant)
    props = [p for p in election_properties() if p.name == "at most one leader"]
    result = check(system, props, symmetry=symmetry, reduction=reduction)
    seconds = time.perf_counter() - start
    status = result.discoveries["at most one leader"].status
    report = {"states": result.states, "seconds": seconds, "verdict": str(status)}
    print(json.dumps({**report, "peak_mb": _own_peak_mb()}))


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
    out, wall, peak, finished = _run_child(command, cwd=None, seconds=seconds)
    setting = ("rotations + " if symmetry else "") + reduction
    lines = [x for x in out.splitlines() if x.startswith("{")]
    if not finished or not lines:
        why = f"over {seconds:.0f} s" if not finished else out.strip().splitlines()[-1:]
        return Run("rolltrack", setting, n, None, wall, peak, f"incomplete: {why}")
    report = json.loads(lines[-1])
    verdict = report["verdict"].rsplit(".", 1)[-1].lower()
    checked = float(report["seconds"])  # building the model and checking it
    peak = float(report["peak_mb"])
    return Run("rolltrack", setting, n, report["states"], checked, peak, verdict, wall - checked)


def _row(run: Run, base: Run | None) -> str:
    states = f"{run.states:,}" if run.states is not None else "-"
    states = f">= {states}" if run.verdict.startswith("incomplete") and run.states else states
    ratio = f"{run.seconds / max(base.seconds, 1e-3):.2f}" if base is not None else ""
    built = f"{run.build_seconds:.1f}" if run.build_seconds else ""
    return (
        f"| {run.tool} | {run.setting} | {run.n} | {states} | {run.seconds:.2f} | {built} "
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
    parser = argparse.ArgumentParser(prog="python -m bench.spin.run", description=__doc__)
    parser.add_argument("--sizes", type=int, nargs="+", default=[3, 4, 5], metavar="N")
    parser.add_argument("--ids", type=int, metavar="K", help="ids drawn from 1..K (default N)")
    parser.add_argument("--variant", default="correct", choices=VARIANTS)
    parser.add_argument("--seconds", type=float, default=300, help="wall cap per run")
    parser.add_argument("--memory", type=int, default=4096, metavar="MB", help="cap per run")
    opts = parser.parse_args(args)
    if ensure_spin() is None:
        print("spin: SPIN is not installed and cannot be (apt-get install -y spin): skipped")
        return 0
    caps = {"seconds": opts.seconds, "memory_mb": opts.memory}
    print(
        f"Itai-Rodeh election, {opts.variant}, ids 1..{opts.ids or 'N'}, rounds capped at "
        f"{ROUNDS}, FIFO, property: at most one leader; caps {opts.seconds:.0f} s, "
        f"{opts.memory} MB per run"
    )
    print("| tool | setting | N | states | seconds | setup s | peak MB | verdict | ours/SPIN |")
    print("|---|---|---|---|---|---|---|---|---|")
    for n in opts.sizes:
        k = opts.ids or n
        base = spin(n, k, opts.variant, **caps)
        print(_row(base, None), flush=True)
        complete = not base.verdict.startswith("incomplete")
        for symmetry in (False, True):
            run = ours(n, k, opts.variant, symmetry=symmetry, **caps)
            print(_row(run, base if complete else None), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
