"""The parallel breadth-first search (`protocol.checker.parallel`) finds what the serial one does.

On models of the suite (the bench reference model's ring of bit flippers, Itai-Rodeh election
N = 3 and 4, with rotations too, loop detection on chains and a ring) the states, transitions,
depth and verdicts of ``check(..., workers=K)`` equal the serial search's; known-buggy variants
are caught with a counterexample of the serial one's length, which is a real run of the model
ending in a violating state and is shortest (the serial search bounded one step short of it
finds nothing). Bounds stop it as they stop the serial search; a worker that dies or fails
stops it with a clear error; the command line takes ``--workers`` and refuses bad values.
"""

from __future__ import annotations

import argparse
import os
import signal
from pathlib import Path
from typing import Any

import pytest

from bench.checker import _property, _system
from protocol.checker import Bounds, Kind, Property, Result, always, check, explore
from protocol.checker.coordinator import WorkerDiedError
from protocol.checker.parallel import (
    ParallelError,
    WorkerError,
    explore_parallel,
    refusal,
)
from protocol.checker.partition import owners
from protocol.checker.trace import Trace
from protocol.guard import Interrupted
from protocol.system import System
from sim.cli import main
from sim.errors import EXIT_STOPPED, exit_code
from specs.commands import check as check_command
from specs.commands.models import build_model

SAFE = [
    "election -n 3",
    "election -n 4",
    "election -n 4 --symmetry",
    "loop -n 4",  # a chain
    "loop -n 3 --changes 1",
    "loop -n 3 --topology 0.B-1.F,1.B-2.F,2.B-0.F",  # a ring
]

BUGGY = [
    "election -n 3 --variant no-clash-bit",  # two leaders
    "election -n 3 --variant no-rounds-non-fifo",
    "election -n 3 --variant hop-size-minus-one",  # stuck without one leader who knows it
    "mutex --variant naive",  # both in the critical section
    "loop -n 4 --changes 0 --variant wrong-port",  # a false loop
    "loop -n 3 --changes 0 --variant short-timeout",
    "loop -n 3 --changes 0 --variant wrong-reset",
]


def build(argv: str) -> tuple[System, list[Property], bool]:
    """The model ``rolltrack check ARGV`` builds, its safety properties, and ``--symmetry``."""
    parser = argparse.ArgumentParser()
    check_command.register(parser.add_subparsers(dest="command"))
    words = argv.split()
    if "--topology" in words:
        at = words.index("--topology") + 1
        words[at] = words[at].replace(",", " ")
    args = parser.parse_args(["check", *words])
    built = build_model(args)
    safety = [p for p in built.properties if not p.kind.liveness]
    return built.system, safety, bool(getattr(args, "symmetry", False))


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def summary(result: Result) -> tuple[object, ...]:
    verdicts = {
        name: (d.kind, d.status, d.detail, None if d.trace is None else len(d.trace))
        for name, d in result.discoveries.items()
    }
    return result.states, result.transitions, result.depth, result.complete, verdicts


def assert_real(system: System, trace: Trace, prop: Property | None) -> None:
    """``trace`` is a run of ``system`` from an initial state, ending where ``prop`` fails."""
    initial = {key for _, key in system.initial()}
    assert trace.steps[0].key in initial
    for before, after in zip(trace.steps, trace.steps[1:], strict=False):
        assert after.action is not None
        nexts = [k for a, bs in system.successors(before.key) if a == after.action for _, k in bs]
        assert after.key in nexts
    last = trace.steps[-1].key
    if prop is not None and prop.kind is Kind.ALWAYS:
        assert not prop(system.view(last))
    if prop is not None and prop.kind is Kind.DEADLOCK:  # stuck, and not as it should be
        assert not system.successors(last) and not prop(system.view(last))


@pytest.mark.parametrize("argv", SAFE)
def test_the_parallel_search_finds_what_the_serial_one_does(argv: str) -> None:
    system, props, sym = build(argv)
    serial = summary(check(system, props, symmetry=sym))
    for workers in (2, 3):
        system, props, sym = build(argv)
        assert summary(check(system, props, symmetry=sym, workers=workers)) == serial, workers


def test_the_reference_model_is_partitioned_and_counted_alike() -> None:
    """The bench's reference model (its ring of 4: 12^4 states): equal counts, and both
    workers own about half of the states."""
    exp = explore(_system(4), [_property()])
    run_ = explore_parallel(_system(4), [_property()], workers=2)
    assert (run_.states, run_.transitions, run_.depth, run_.complete) == (
        len(exp.graph),
        exp.transitions,
        exp.depth,
        True,
    )
    assert run_.states == 12**4 and sum(run_.per_worker) == run_.states
    assert min(run_.per_worker) > 0.4 * run_.states
    shm = explore_parallel(_system(4), [_property()], workers=2, transport="shm")
    assert (shm.states, shm.transitions, shm.depth) == (run_.states, run_.transitions, run_.depth)


@pytest.mark.parametrize("rotations", [False, True])
def test_workers_on_the_numpy_core_find_what_the_python_core_does(rotations: bool) -> None:
    """Where the numpy core applies (the reference model, with its rotations too) the
    workers expand with it by default: the same counts as serial and as Python workers."""
    from protocol.checker import Symmetry

    def counts(run_: Any) -> tuple[int, int, int]:
        return run_.states, run_.transitions, run_.depth

    sym = Symmetry(_system(4)) if rotations else None
    exp = explore(_system(4), [_property()], symmetry=sym)
    serial = (len(exp.graph), exp.transitions, exp.depth)
    runs = {}
    for core in ("auto", "numpy", "python"):
        system = _system(4)
        sym = Symmetry(system) if rotations else None
        runs[core] = explore_parallel(system, [_property()], workers=2, symmetry=sym, core=core)
    assert [r.core for r in runs.values()] == ["numpy", "numpy", "python"]
    assert {core: counts(r) for core, r in runs.items()} == dict.fromkeys(runs, serial)
    system, props, _ = build("election -n 3")  # an abstracted system: not the numpy core's
    with pytest.raises(ParallelError, match="`core` numpy"):
        explore_parallel(system, props, workers=2, core="numpy")


@pytest.mark.parametrize(
    ("variant", "n", "k"), [("no-clash-bit", 3, 3), ("no-clash-bit", 4, 2), ("correct", 4, 2)]
)
def test_numpy_workers_catch_the_election_twin_s_bugs(variant: str, n: int, k: int) -> None:
    """The SPIN twin of the election is the numpy core's: its workers find the serial
    search's states, verdicts and trace lengths, and the buggy twin's two leaders."""
    from bench.spin.run import ours_model
    from specs.election import election_properties

    props = [p for p in election_properties() if not p.kind.liveness]
    serial = check(ours_model(n, k, variant), props)
    system = ours_model(n, k, variant)  # its interned tables give the trace's keys meaning
    parallel = check(system, props, workers=2)
    assert summary(parallel) == summary(serial)
    two_leaders = parallel.discoveries["at most one leader"].status == "violated"
    assert two_leaders == (variant != "correct")  # (capped rounds may end with none: deadlock)
    for d in parallel.violations:
        if d.trace is not None:
            assert_real(system, d.trace, next(p for p in props if p.name == d.name))


def test_numpy_workers_do_not_evaluate_properties_on_the_overflow() -> None:
    """The bit flippers with capacity 1 overflow (the key OVERFLOW, kept as an all-zero
    placeholder row): numpy workers must not evaluate a property on that row (its modules
    read as crashed, which "bits are bits" cannot index), as the serial search does not."""
    from bench.checker import Flip
    from protocol.network import Network
    from specs.toys import ring

    def make() -> System:
        return System(ring(3), Flip(), network=Network(capacity=1))

    serial = check(make(), [_property()])
    assert serial.discoveries["channel capacity"].status == "violated"
    for workers in (2, 3):
        parallel = check(make(), [_property()], workers=workers, core="auto")
        assert summary(parallel) == summary(serial), workers


def test_an_overflow_that_is_a_workers_first_state_keeps_its_store_flat() -> None:
    """Module 0's first tick either sends two messages into a channel of capacity 1 (the key
    OVERFLOW, which goes to worker 0) or sends none; module 1 is done. Worker 0 owns neither
    the initial state nor the other state of depth 1, so OVERFLOW is the first key its store
    meets: the store must stay one of flat keys (numpy workers read its rows)."""
    from fractions import Fraction

    from protocol.automaton import Automaton, Event, Outcome, Outcomes, Send, Tick, stay
    from protocol.network import Network
    from protocol.topology import Port
    from specs.toys import ring

    class Burst(Automaton[int]):
        name = "burst"

        def initial(self) -> int:
            return 0

        def step(self, state: int, event: Event) -> Outcomes[int]:
            if isinstance(event, Tick) and state == 0:
                two = (Send(Port.BACK, "a"), Send(Port.BACK, "b"))
                return (Outcome(Fraction(1, 2), 1, two), Outcome(Fraction(1, 2), 2, ()))
            if isinstance(event, Tick) and 2 <= state < 9:
                return (Outcome(Fraction(1), state + 1, ()),)
            return stay(state)

    def make() -> System:
        return System(ring(2), Burst(), network=Network(capacity=1), initial=[[0, 9]])

    small = always("small", lambda v: all(s < 20 for s in v.modules))
    serial = check(make(), [small])
    assert serial.discoveries["channel capacity"].status == "violated" and serial.states == 10
    for core in ("auto", "python"):
        assert summary(check(make(), [small], workers=2, core=core)) == summary(serial), core


def test_auto_workers_go_on_when_a_look_up_table_would_outgrow_its_limit(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """As the serial ``auto``: a numpy worker whose look-up table would outgrow its limit
    (lowered here, inherited by the forked workers) expands state by state from there on,
    with the serial counts and verdicts; ``core`` numpy raises it."""
    from bench.spin.run import ours_model
    from protocol.checker import frontier_tables
    from protocol.checker.frontier_tables import TableLimitError
    from specs.election import election_properties

    props = [p for p in election_properties() if not p.kind.liveness]
    serial = check(ours_model(3, 3), props)
    monkeypatch.setattr(frontier_tables, "_MAX_CELLS", 1024)  # the pushes need 64 x 256
    assert summary(check(ours_model(3, 3), props, workers=2)) == summary(serial)
    with pytest.raises(TableLimitError):
        explore_parallel(ours_model(3, 3), props, workers=2, core="numpy")


def test_shared_memory_catches_the_bug_and_leaves_no_segment() -> None:
    from glob import glob

    system, props, _ = build("election -n 3 --variant no-clash-bit")
    serial = check(system, props)
    system, props, _ = build("election -n 3 --variant no-clash-bit")
    shm = explore_parallel(system, props, workers=3, transport="shm")
    assert shm.discoveries["at most one leader"].trace is not None
    assert len(shm.discoveries["at most one leader"].trace or ()) == len(
        serial.discoveries["at most one leader"].trace or ()
    )
    doomed = _Doomed(build("election -n 3")[0], lambda: os.kill(os.getpid(), signal.SIGKILL))
    with pytest.raises(WorkerError):
        explore_parallel(doomed.system, props, workers=2, transport="shm")
    assert not glob(f"/dev/shm/rt{os.getpid()}_*")


def test_owners_use_the_top_of_the_hash() -> None:
    """Owners spread over every worker and a store's home slots (the low bits of the same
    hash) still spread within one worker's keys."""
    keys = [i.to_bytes(4, "little") for i in range(4096)]
    mine = owners(b"".join(keys), 4, 2)
    assert {0, 1} == set(mine.tolist())
    from protocol.checker.store import row_hash

    low = {row_hash(k) & 1 for k, o in zip(keys, mine.tolist(), strict=True) if o == 0}
    assert low == {0, 1}


@pytest.mark.parametrize("argv", BUGGY)
def test_a_buggy_variant_is_caught_with_a_shortest_counterexample(argv: str) -> None:
    system, props, _ = build(argv)
    serial = check(system, props)
    system, props, _ = build(argv)
    parallel = check(system, props, workers=2)
    assert parallel.violations, f"{argv}: the bug went unnoticed"
    assert summary(parallel) == summary(serial)
    named = {p.name: p for p in props}
    traced = [d for d in parallel.violations if d.trace is not None]
    assert traced and all(d.kind is Kind.SOMETIMES for d in parallel.violations if not d.trace)
    for d in traced:
        assert d.trace is not None
        assert_real(system, d.trace, named.get(d.name))
        if d.kind is Kind.ALWAYS:  # one step short, the serial search finds no violation
            short = check(system, props, bounds=Bounds(max_depth=len(d.trace) - 1))
            assert short.discoveries[d.name].status != "violated"


def test_max_states_and_max_depth_are_honoured() -> None:
    system, props, _ = build("election -n 4")
    capped = check(system, props, workers=2, bounds=Bounds(max_states=500))
    assert (capped.states, capped.complete, capped.stopped) == (500, False, "max_states")
    assert {d.status for d in capped.discoveries.values() if d.kind is Kind.ALWAYS} == {"unknown"}
    deep = check(system, props, workers=2, bounds=Bounds(max_depth=6))
    flat = check(system, props, bounds=Bounds(max_depth=6))
    assert (deep.states, deep.depth, deep.stopped) == (flat.states, flat.depth, "max_depth")
    quick = check(system, props, workers=2, bounds=Bounds(max_seconds=1e-9))
    assert (quick.complete, quick.stopped) == (False, "max_seconds")
    small = check(system, props, workers=2, bounds=Bounds(max_memory_mb=1))
    assert (small.complete, small.stopped) == (False, "max_memory")


class _Doomed:
    """``next_keys`` of a system, but ``act`` is called first in a worker (not here)."""

    def __init__(self, system: System, act: Any) -> None:
        home, plain = os.getpid(), type(system).next_keys

        def next_keys(self: System, key: bytes) -> list[Any] | None:
            if os.getpid() != home:
                act()
            return plain(self, key)

        system.__class__ = type("Doomed", (type(system),), {"next_keys": next_keys})
        self.system = system


def test_a_killed_worker_stops_the_search_with_a_clear_error() -> None:
    system, props, _ = build("election -n 3")
    doomed = _Doomed(system, lambda: os.kill(os.getpid(), signal.SIGKILL)).system
    with pytest.raises(
        WorkerDiedError, match=r"worker \d of 2 \(pid \d+\) was killed by signal 9"
    ) as got:
        check(doomed, props, workers=2)
    # the CLI says it as a stop (exit 3: most often the machine's memory), not as a bug (4)
    code, line = exit_code(got.value, ())
    assert code == EXIT_STOPPED and "--max-memory" in line and "bug" not in line


def test_a_failing_worker_raises_its_error_here() -> None:
    def fail() -> None:
        raise ArithmeticError("boom in a worker")

    system, props, _ = build("election -n 3")
    with pytest.raises(ArithmeticError, match="boom in a worker"):
        check(_Doomed(system, fail).system, props, workers=2)


class _TwoPartError(Exception):
    """An error whose constructor takes two arguments: it pickles, but does not unpickle."""

    def __init__(self, what: str, where: str) -> None:
        super().__init__(f"{what} at {where}")


def test_a_worker_s_error_that_does_not_unpickle_is_still_said() -> None:
    """A property that raises, in the workers' labelling, an error pickle cannot rebuild:
    the search stops with its type and message, not with the unpickling's TypeError."""

    def both_flipped(view: Any) -> bool:
        if view.modules[0][0] == 1 and view.modules[1][0] == 1:
            raise _TwoPartError("both flipped", "a worker")
        return True

    with pytest.raises(_TwoPartError):
        check(_system(3), [always("never both flipped", both_flipped)])
    for core in ("auto", "python"):
        with pytest.raises(RuntimeError, match="_TwoPartError: both flipped at a worker"):
            check(_system(3), [always("never both flipped", both_flipped)], workers=2, core=core)


def test_ctrl_c_stops_every_worker_with_a_partial_result(tmp_path: Path) -> None:
    once = tmp_path / "sent"
    home = os.getpid()

    def interrupt() -> None:
        try:
            os.close(os.open(once, os.O_CREAT | os.O_EXCL))
        except FileExistsError:
            return
        os.kill(home, signal.SIGINT)

    system, props, _ = build("election -n 4")
    with pytest.raises(Interrupted) as stop:
        check(_Doomed(system, interrupt).system, props, workers=2)
    partial = stop.value.partial
    assert isinstance(partial, Result) and partial.stopped == "interrupted"
    assert partial.states < 20_392


def test_unsupported_checks_are_refused_naming_the_field() -> None:
    system, props, _ = build("election -n 3")
    live = [*props, *(p for p in build_model_props("election -n 3") if p.kind.liveness)]
    cases: list[tuple[dict[str, Any], str]] = [
        ({"workers": 0}, r"`workers` must be 1\.\.64, got 0"),
        ({"workers": 65}, r"`workers` must be 1\.\.64"),
        ({"workers": 2, "reduction": "por"}, "`reduction`"),
        ({"workers": 2, "store": "object"}, "`store`"),
        ({"workers": 2, "edges": True}, "keeps no edges"),
    ]
    for options, said in cases:
        with pytest.raises(ParallelError, match=said):
            check(system, props, **options)
    if any(p.kind.liveness for p in live):
        with pytest.raises(ParallelError, match="liveness"):
            check(system, live, workers=2)
    assert refusal(system, props, workers=1) is None


def build_model_props(argv: str) -> list[Property]:
    parser = argparse.ArgumentParser()
    check_command.register(parser.add_subparsers(dest="command"))
    return list(build_model(parser.parse_args(["check", *argv.split()])).properties)


def test_a_liveness_property_is_refused() -> None:
    system, props, _ = build("loop -n 3")
    live = [p for p in build_model_props("loop -n 3") if p.kind.liveness]
    assert live
    with pytest.raises(ParallelError, match=r"`workers` > 1 checks safety only.*`safety_only`"):
        check(system, [*props, *live], workers=2)


def test_the_cli_takes_workers_and_refuses_bad_values(capsys: pytest.CaptureFixture[str]) -> None:
    tables = []
    for workers in ("1", "2"):
        code, out, _ = run(capsys, "check", "election", "-n", "3", "--workers", workers)
        assert code == 0
        tables.append([line for line in out.splitlines() if "states/s" not in line])
    assert tables[0] == tables[1]
    code, out, _ = run(
        capsys, "check", "mutex", "--variant", "naive", "--safety-only", "--workers", "2"
    )
    assert code == 1 and "violated" in out
    for bad, said in [
        ("0", "--workers must be at least 1"),
        ("99", "--workers must be at most 64"),
        ("two", "--workers"),
    ]:
        code, _, err = run(capsys, "check", "election", "-n", "3", "--workers", bad)
        assert code == 2 and said in err and err.count("\n") == 1
    code, _, err = run(capsys, "check", "loop", "-n", "3", "--workers", "2")
    assert code == 2 and "--safety-only" in err and err.count("\n") == 1
    code, _, err = run(
        capsys, "check", "election", "-n", "3", "--workers", "2", "--reduction", "por"
    )
    assert code == 2 and "--reduction" in err and err.count("\n") == 1


def test_without_fork_more_than_one_worker_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    import multiprocessing

    monkeypatch.setattr(multiprocessing, "get_all_start_methods", lambda: ["spawn"])
    system, props, _ = build("election -n 3")
    with pytest.raises(ParallelError, match="fork start method"):
        check(system, props, workers=2)
    assert check(system, props).complete  # one process needs no fork


def test_one_worker_is_the_serial_search() -> None:
    system, props, _ = build("election -n 3")
    result = check(system, [*props, always("true", lambda v: True)], workers=1)
    assert result.exploration is not None  # the serial path, unchanged
