"""The numpy core (`protocol.checker.frontier`) explores exactly what the Python core does.

On every plain `System` model of the suite it supports (the bench's reference model, the
SPIN twin of the election for N = 3..5 and its buggy variants, ring size, and small models
that reach its corners: overflow, several outcomes merged per action, a module that has not
started, 32-bit keys), both cores must give the same states in the same order (read through
the system's tables: the numpy core interns values in another order, so the bytes may
differ), the same parents, transitions, depth, terminal states, labels and discoveries with
traces of the same length through the same states, under every state bound tried. What it
does not support is refused naming the field, and ``auto`` then runs the Python core.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable
from fractions import Fraction
from typing import Any

import numpy as np
import pytest

from bench.checker import Flip
from bench.checker import _property as bits_are_bits
from bench.checker import _system as flip_ring
from bench.spin.run import ours_model
from protocol.automaton import Automaton, Event, Outcome, Outcomes, Receive, Send, Tick, stay
from protocol.checker import Bounds, Symmetry, check, deadlock, explore
from protocol.checker.bfs import Exploration
from protocol.checker.frontier import CoreError, refusal
from protocol.checker.frontier_labels import ADAPT, AUDIT, ReadsError, Values
from protocol.checker.frontier_tables import distinct_rows
from protocol.checker.model import OVERFLOW
from protocol.checker.properties import Property, always, sometimes
from protocol.network import Network, Overflow
from protocol.slots import NOT_STARTED
from protocol.system import System
from protocol.topology import Port
from protocol.view import View
from sim.cli import main
from specs.election import LEADER_READS, election_properties, election_system, leaders
from specs.loop_models import LoopConfig
from specs.registry import build
from specs.ringsize import ringsize_properties, ringsize_system
from specs.toys import ring

SAFETY = [p for p in election_properties() if not p.kind.liveness]


def states(exp: Exploration) -> list[Any]:
    """Every state in id order, as its values (interned ids read through the tables)."""
    return [_values(exp.model, key) for key in exp.graph.keys]


def _values(system: Any, key: Any) -> Any:
    if key == OVERFLOW:
        return key
    view = system.view(key)
    rest = view.vec[system.n + system.channels :]
    return view.modules, tuple(view.channel(c) for c in range(system.channels)), tuple(rest)


def discoveries(exp: Exploration) -> dict[str, tuple[str, list[Any] | None]]:
    return {
        name: (d.status, None if d.trace is None else [_values(exp.model, k) for k in d.trace.keys])
        for name, d in exp.discoveries.items()
    }


def both(make: Any, props: list[Property], **options: Any) -> tuple[Exploration, Exploration]:
    """The same exploration by each core (fresh systems: each interns its own values)."""
    fast = explore(make(), props, core="numpy", **options)
    slow = explore(make(), props, core="python", **options)
    assert (fast.core, slow.core) == ("numpy", "python")
    return fast, slow


def assert_same(fast: Exploration, slow: Exploration) -> None:
    assert len(fast.graph) == len(slow.graph)
    assert (fast.transitions, fast.depth) == (slow.transitions, slow.depth)
    assert (fast.complete, fast.stopped) == (slow.complete, slow.stopped)
    assert states(fast) == states(slow)
    assert list(fast.graph.parent) == list(slow.graph.parent)
    assert fast.terminal == slow.terminal
    assert fast.labels == slow.labels
    assert list(fast.discoveries) == list(slow.discoveries)  # found in the same order
    assert discoveries(fast) == discoveries(slow)


# -- models that reach the corners of the vectorised steps ---------------------------------------
class Coin(Automaton[int]):
    """A tick moves on and sends heads or tails (two outcomes): on a full drop-on-full
    channel both give the same key, which the action must count once."""

    name = "coin"

    def initial(self) -> int:
        return 0

    def step(self, state: int, event: Event) -> Outcomes[int]:
        if isinstance(event, Tick):
            nxt = (state + 1) % 3
            half = Fraction(1, 2)
            return (
                Outcome(half, nxt, (Send(Port.BACK, "heads"),)),
                Outcome(half, nxt, (Send(Port.BACK, "tails"),)),
            )
        if isinstance(event, Receive):
            return stay(state if event.msg == "heads" else (state + 2) % 3)
        return stay(state)


def coin_ring() -> System:
    return System(ring(3), Coin(), network=Network(capacity=1, overflow=Overflow.DROP))


def overflowing_ring() -> System:
    """Flip with capacity 1 and overflow FAIL: a second tick overfills (the key OVERFLOW)."""
    return System(ring(3), Flip(), network=Network(capacity=1))


def asleep_ring() -> System:
    """Module 0 has not started: the first delivery to it starts it (the system's own slow
    path, which the numpy core hands such runs to)."""
    return System(
        ring(3),
        Flip(),
        network=Network(capacity=1, overflow=Overflow.DROP),
        initial=[[NOT_STARTED, (0, 0), (1, 0)]],
    )


def wide_ring() -> System:
    return System(ring(3), Flip(), network=Network(capacity=2, overflow=Overflow.DROP), wide=True)


MODELS = {
    "reference ring of 4": (lambda: flip_ring(4), [bits_are_bits()]),
    "election twin N=3": (lambda: ours_model(3, 3), SAFETY),
    "election twin N=4 ids 1..2": (lambda: ours_model(4, 2), SAFETY),
    "election twin N=4": (lambda: ours_model(4, 4), SAFETY),
    "election twin N=5 ids 1..2": (lambda: ours_model(5, 2), SAFETY),
    "election twin N=3, modules started one at a time": (
        lambda: ours_model(3, 3, interleaved=True),
        SAFETY,
    ),
    "election twin N=4 ids 1..2, started one at a time": (
        lambda: ours_model(4, 2, interleaved=True),
        SAFETY,
    ),
    "no clash bit N=4": (lambda: ours_model(4, 4, "no-clash-bit"), SAFETY),
    "hop size minus one N=4": (lambda: ours_model(4, 2, "hop-size-minus-one"), SAFETY),
    "hop size plus one N=3": (lambda: ours_model(3, 3, "hop-size-plus-one"), SAFETY),
    "no clash bit N=3, started one at a time": (
        lambda: ours_model(3, 3, "no-clash-bit", interleaved=True),
        SAFETY,
    ),
    "ring size N=3": (lambda: ringsize_system(3, 2), ringsize_properties(3)),
    "ring size N=4": (lambda: ringsize_system(4, 2), ringsize_properties(4)),
    "coin ring": (coin_ring, [sometimes("all at 2", lambda v: v.modules == (2, 2, 2))]),
    "overflowing ring": (overflowing_ring, [bits_are_bits(), deadlock("stuck")]),
    "ring with a sleeper": (
        asleep_ring,
        [always("awake bits", lambda v: all(s is NOT_STARTED or s[0] < 2 for s in v.modules))],
    ),
    "32-bit keys": (wide_ring, [bits_are_bits()]),
}


@pytest.mark.parametrize("name", list(MODELS))
def test_both_cores_find_the_same_states_transitions_and_verdicts(name: str) -> None:
    make, props = MODELS[name]
    safety = [p for p in props if not p.kind.liveness]
    fast, slow = both(make, safety)
    assert_same(fast, slow)


@pytest.mark.long
@pytest.mark.parametrize(
    "make", [lambda: flip_ring(5), lambda: ours_model(5, 5)], ids=["reference", "election N=5"]
)
def test_both_cores_agree_on_the_benchmark_models(make: Any) -> None:
    props = [bits_are_bits()] if make().n == 5 and isinstance(make().automaton, Flip) else SAFETY
    assert_same(*both(make, props))


def test_the_corner_models_reach_their_corners() -> None:
    """Not blind: the overflow is found, a coin's equal outcomes are counted once, and the
    sleeper is woken by a delivery."""
    fast, _ = both(overflowing_ring, [bits_are_bits()])
    assert fast.discoveries["channel capacity"].status == "violated"
    assert fast.graph.index.get(OVERFLOW) is not None
    system = coin_ring()
    coin = explore(system, [], core="numpy")
    keys = list(coin.graph.keys)
    merged = sum(sum(len(b) for _, b in system.successors(k)) for k in keys)
    # Two outcomes per tick of each of the 3 modules, one per delivery.
    unmerged = sum(6 + sum(int(c != 0) for c in system.decode(k)[3:9]) for k in keys)
    assert coin.transitions == merged < unmerged
    fast, slow = both(asleep_ring, [])
    assert_same(fast, slow)
    sleeper = asleep_ring()
    woken = [k for k in fast.graph.keys if isinstance(k, bytes) and sleeper.decode(k)[0] > 1]
    assert woken  # a delivery started module 0 (its start, then the receive)


def orbits(exp: Exploration) -> list[frozenset[Any]]:
    """Every state in id order as its orbit under the symmetry (the cores may pick other
    representatives: the smallest vector of ids, interned in another order)."""
    sym = exp.symmetry
    assert sym is not None
    return [
        frozenset([k])
        if k == OVERFLOW
        else frozenset(_values(exp.model, sym.apply(k, g)) for g in range(sym.order))
        for k in exp.graph.keys
    ]


SYMMETRIC: dict[str, tuple[Callable[[], System], list[Property]]] = {
    "reference ring of 4": (lambda: flip_ring(4), [bits_are_bits()]),
    "election twin N=4": (lambda: ours_model(4, 4), SAFETY),
    "election twin N=5 ids 1..2": (lambda: ours_model(5, 2), SAFETY),
    "no clash bit N=4 ids 1..2": (lambda: ours_model(4, 2, "no-clash-bit"), SAFETY),
    "ring size N=4": (lambda: ringsize_system(4, 2), ringsize_properties(4)),
}


def assert_same_orbits(fast: Exploration, slow: Exploration) -> None:
    """Complete explorations under symmetry: the same orbits, each at the same depth, the
    same counts, terminal orbits and verdicts with traces of the same length. Not the same
    order: a representative is the smallest vector of interned ids, the cores intern in
    another order, so they may keep another member of an orbit, whose actions come in
    another order."""
    assert fast.complete and slow.complete
    assert (len(fast.graph), fast.transitions, fast.depth) == (
        len(slow.graph),
        slow.transitions,
        slow.depth,
    )

    def placed(exp: Exploration) -> Counter[tuple[frozenset[Any], int]]:
        parent, depth = exp.graph.parent, [0] * len(exp.graph)
        for i in range(len(exp.graph)):
            depth[i] = 0 if parent[i] < 0 else depth[parent[i]] + 1
        return Counter(zip(orbits(exp), depth, strict=True))

    assert placed(fast) == placed(slow)
    ends = [Counter(orbits(e)[i] for i in e.terminal) for e in (fast, slow)]
    assert ends[0] == ends[1]
    assert {n: (d.status, d.trace and len(d.trace)) for n, d in fast.discoveries.items()} == {
        n: (d.status, d.trace and len(d.trace)) for n, d in slow.discoveries.items()
    }


@pytest.mark.parametrize("name", list(SYMMETRIC))
def test_both_cores_agree_under_rotations(name: str) -> None:
    """Symmetry as column permutations (`assert_same_orbits`; traces replay on the real
    model)."""
    make, props = SYMMETRIC[name]
    safety = [p for p in props if not p.kind.liveness]
    one, other = make(), make()
    fast = explore(one, safety, core="numpy", symmetry=Symmetry(one))
    slow = explore(other, safety, core="python", symmetry=Symmetry(other))
    assert fast.core == "numpy" and fast.symmetry is not None and fast.symmetry.order > 1
    assert_same_orbits(fast, slow)


def test_an_asymmetric_property_is_caught_under_rotations_by_the_numpy_core() -> None:
    from protocol.checker import SymmetryError

    lopsided = sometimes("module 0 flipped", lambda v: v.modules[0][0] == 1)
    system = flip_ring(4)
    with pytest.raises(SymmetryError, match="symmetry reduction would be unsound"):
        explore(system, [lopsided], core="numpy", symmetry=Symmetry(system))


@pytest.mark.parametrize("bound", [1, 2, 5, 17, 100, 1000, 4000, 9000, 20_000])
def test_a_state_bound_stops_both_cores_before_the_same_state(bound: int) -> None:
    fast, slow = both(lambda: ours_model(4, 4), SAFETY, bounds=Bounds(max_states=bound))
    assert_same(fast, slow)
    assert len(fast.graph) >= min(bound, 47_617)
    assert fast.complete == (bound > 47_617)


@pytest.mark.parametrize("depth", [1, 3, 10, 30])
def test_a_depth_bound_stops_both_cores_at_the_same_level(depth: int) -> None:
    assert_same(*both(lambda: flip_ring(4), [bits_are_bits()], bounds=Bounds(max_depth=depth)))


def test_auto_takes_the_python_core_when_a_look_up_table_would_outgrow_its_limit(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A model with many distinct values needs look-up tables beyond the numpy core's limit
    (`frontier_tables._MAX_CELLS`, lowered here so that a small model reaches it): ``auto``
    must not fail where the Python core completes, ``numpy`` says so."""
    from protocol.checker import frontier_tables
    from protocol.checker.frontier_tables import TableLimitError

    monkeypatch.setattr(frontier_tables, "_MAX_CELLS", 1024)  # the pushes need 64 x 256
    slow = explore(ours_model(3, 3), SAFETY, core="python")
    auto = explore(ours_model(3, 3), SAFETY, core="auto")
    assert_same(auto, slow)
    with pytest.raises(TableLimitError):
        explore(ours_model(3, 3), SAFETY, core="numpy")


def test_a_property_is_not_evaluated_past_its_verdict_in_a_batch() -> None:
    """The Python core stops evaluating a property at the state that decides it; one that
    would raise on a later state of the same level (here state 2, after the violation at
    state 1) must not raise on the numpy core either."""

    def first_not_flipped(view: View) -> bool:
        modules = view.modules
        if modules[1][0] == 1:
            raise ArithmeticError("evaluated past its verdict")
        return bool(modules[0][0] != 1)

    prop = always("module 0 never flips", first_not_flipped)
    fast, slow = both(lambda: flip_ring(3), [prop], bounds=Bounds(max_depth=1))
    assert_same(fast, slow)
    assert fast.discoveries["module 0 never flips"].status == "violated"


@pytest.mark.parametrize(
    ("variant", "n", "k", "name", "steps"),
    [
        ("no-clash-bit", 3, 3, "at most one leader", 7),
        ("no-clash-bit", 4, 2, "at most one leader", 10),
        ("no-clash-bit", 5, 2, "at most one leader", 14),
        ("hop-size-minus-one", 4, 2, "ends with one leader who knows it", 10),
        ("hop-size-minus-one", 5, 2, "ends with one leader who knows it", 15),
    ],
)
def test_buggy_elections_are_caught_with_shortest_traces_by_both_cores(
    variant: str, n: int, k: int, name: str, steps: int
) -> None:
    found = {}
    for core in ("numpy", "python"):
        result = check(ours_model(n, k, variant), SAFETY, core=core)
        d = result.discoveries[name]
        assert d.status == "violated" and d.trace is not None
        found[core] = (len(d.trace), result.states, result.transitions)
    assert found["numpy"] == found["python"] and found["numpy"][0] == steps
    if name == "at most one leader":  # shortest: one step less finds nothing
        short = check(
            ours_model(n, k, variant),
            [p for p in SAFETY if p.name == name],
            core="numpy",
            bounds=Bounds(max_depth=steps - 1),
        )
        assert short.discoveries[name].status == "unknown"


def test_the_correct_twin_keeps_one_leader_on_both_cores() -> None:
    for core in ("numpy", "python"):
        result = check(ours_model(4, 4), SAFETY, core=core)
        assert result.discoveries["at most one leader"].status == "holds"


# -- properties decided a batch at a time --------------------------------------------------------
def _rows(system: System) -> np.ndarray[Any, Any]:
    """The reachable states of ``system`` as rows of slots."""
    keys = [k for k in explore(system, [], core="python").graph.keys if isinstance(k, bytes)]
    return np.frombuffer(b"".join(keys), dtype="<u2").reshape(len(keys), -1)


def _one_by_one(system: System, prop: Property, rows: np.ndarray[Any, Any]) -> list[bool]:
    return [bool(prop.predicate(View(system, row))) for row in rows.tolist()]


@pytest.mark.parametrize(
    "prop",
    [
        bits_are_bits(),
        always(
            "module 0 flipped or its channel full",
            lambda v: v.modules[0][0] == 0 or bool(v.channel(1)),
        ),
        always("raw slots", lambda v: v.vec[0] != v.vec[3]),
        always("channels", lambda v: len(v.in_flight()) < 4),
        always("nothing", lambda v: True),
    ],
    ids=["modules", "what it reads depends on the state", "vec", "in flight", "nothing"],
)
def test_traced_values_equal_the_predicate_on_every_state(prop: Property) -> None:
    system = flip_ring(4)
    rows = _rows(system)
    values = Values(prop, system, lambda vec: View(system, vec), traced=True)
    got = np.concatenate([values.of(rows[a : a + 1000]) for a in range(0, len(rows), 1000)])
    assert got.tolist() == _one_by_one(system, prop, rows)


def test_a_property_of_the_modules_runs_once_per_combination_of_their_states() -> None:
    system = flip_ring(4)
    rows = _rows(system)
    values = Values(bits_are_bits(), system, lambda vec: View(system, vec), traced=True)
    values.of(rows)
    assert len(rows) == 20_736 and values.evaluated <= 4**4 + 1  # (bit, last) per module


def test_a_property_that_reads_everything_drops_its_table() -> None:
    system = flip_ring(4)
    rows = _rows(system)
    raw = always("raw slots", lambda v: sum(v.vec) >= 0)
    values = Values(raw, system, lambda vec: View(system, vec), traced=True)
    assert values.of(rows[: 2 * ADAPT]).all() and not values.traced
    assert values.of(rows[2 * ADAPT :]).all() and values.evaluated == len(rows)


def test_a_property_declared_to_read_only_the_modules_runs_once_per_combination() -> None:
    """ "at most one leader" declares it reads each module's leader bit: 2^4 combinations on
    a ring of 4, plus the audit of the first states."""
    system = ours_model(4, 4)
    rows = _rows(system)
    prop = next(p for p in SAFETY if p.name == "at most one leader")
    values = Values(prop, system, lambda vec: View(system, vec), traced=True)
    got = np.concatenate([values.of(rows[a : a + 5000]) for a in range(0, len(rows), 5000)])
    assert got.tolist() == _one_by_one(system, prop, rows)
    assert values.projected and len(values.answers) <= 2**4
    assert values.evaluated <= 2**4 + AUDIT + len(rows) // 97 + 1 < len(rows) // 10


def test_a_declaration_that_says_too_little_is_caught() -> None:
    """A mutant: a property that also reads a channel but declares the leader bits only."""
    wrong = sometimes(
        "no leader and channel 1 empty",  # channel 1 is full in every initial state
        lambda v: leaders(v) == 0 and not v.channel(1),
        reads=LEADER_READS,
    )
    with pytest.raises(ReadsError, match="reads more than its `reads` declares"):
        explore(ours_model(3, 3), [wrong], core="numpy")
    assert explore(ours_model(3, 3), [wrong], core="python").discoveries


# -- what it does not support: refused naming the field, or the Python core under auto -----------
def _loop() -> System:
    return build("loop", LoopConfig(modules=3)).system


LIVE = election_properties()
BITS = [bits_are_bits()]
REFUSED: dict[str, tuple[Any, list[Property], dict[str, Any], str]] = {
    "object store": (lambda: flip_ring(3), BITS, {"store": "object"}, "`store` flat"),
    "reduction": (lambda: ours_model(3, 3), SAFETY, {"reduction": "por"}, "`reduction`"),
    "liveness": (lambda: ours_model(3, 3), LIVE, {}, "liveness properties"),
    "an abstraction map": (lambda: election_system(3), SAFETY, {}, "Abstracted changes them"),
    "loop detection (timed, oracle)": (_loop, [], {}, "OracleSystem changes them"),
    "a timed network": (
        lambda: System(ring(3), Flip(), network=Network(capacity=1, deadline=1)),
        BITS,
        {},
        "untimed `network`",
    ),
    "workers": (lambda: flip_ring(3), BITS, {"workers": 2}, "`workers` must be 1"),
}


@pytest.mark.parametrize("case", list(REFUSED))
def test_what_the_numpy_core_cannot_explore_is_refused_naming_the_field(case: str) -> None:
    make, props, options, said = REFUSED[case]
    with pytest.raises(CoreError, match=said):
        check(make(), props, core="numpy", **options)
    if "workers" not in options:  # auto takes the Python core, with the same result
        bound = Bounds(max_states=3000)
        auto = check(make(), props, core="auto", bounds=bound, **options)
        plain = check(make(), props, core="python", bounds=bound, **options)
        assert auto.exploration is not None and auto.exploration.core == "python"
        assert (auto.states, auto.transitions) == (plain.states, plain.transitions)


def test_the_refusal_of_a_model_that_is_no_system_and_of_the_full_path() -> None:
    from tests.quality.graphs import GraphModel, sure

    def why(model: Any, *, fast: bool = True) -> str | None:
        return refusal(model, store="flat", symmetry=False, reduction=False, edges=False, fast=fast)

    assert "not a GraphModel" in str(why(GraphModel({0: [("a", None, sure(1))]})))
    assert "fast=False" in str(why(flip_ring(3), fast=False))
    assert why(flip_ring(3)) is None
    with pytest.raises(CoreError, match="`core` must be one of auto, python, numpy"):
        explore(flip_ring(3), core="gpu")


def test_auto_takes_the_numpy_core_where_it_applies() -> None:
    assert explore(flip_ring(3), [bits_are_bits()]).core == "numpy"
    assert explore(flip_ring(3), [bits_are_bits()], edges=True).core == "python"


def test_the_cli_refuses_the_numpy_core_in_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["check", "election", "-n", "3", "--core", "numpy"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "--core numpy" in err, err
    code = main(["check", "ringsize", "-n", "3", "--core", "numpy", "--safety-only"])
    out = capsys.readouterr().out
    assert code == 0 and "complete" in out


@pytest.mark.parametrize(("cols", "high"), [(1, 2), (3, 4), (5, 1), (20, 60_000), (40, 3)])
def test_distinct_rows_are_numpys_unique_rows_in_order_of_first_occurrence(
    cols: int, high: int
) -> None:
    rng = np.random.default_rng(cols)
    rows = rng.integers(0, high, (5000, cols)).astype(np.uint16)
    rows[4000:] = rows[:1000]  # repeats
    first, groups = distinct_rows(rows)
    _, expected = np.unique(rows, axis=0, return_index=True)
    assert first.tolist() == sorted(expected.tolist())
    assert np.array_equal(rows[first[groups]], rows)
    assert np.array_equal(distinct_rows(rows, groups=False)[0], first)


def test_distinct_rows_survive_a_hash_that_merges_everything(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Rows of several words are sorted by a hash of their words and checked against their
    group's first row: with a hash that collides everywhere the exact fallback answers."""
    import protocol.checker.frontier_tables as tables

    rows = np.random.default_rng(7).integers(0, 60_000, (300, 12)).astype(np.uint16)
    rows[200:] = rows[:100]
    rows[:, 8:] = 5  # the last word is the same in every row: with _MIX = 0, so is the hash
    exact = distinct_rows(rows)
    monkeypatch.setattr(tables, "_MIX", np.uint64(0))
    assert len(tables._words(rows)) == 3
    collided = distinct_rows(rows)
    assert [a.tolist() for a in collided] == [a.tolist() for a in exact]
    assert exact[0].tolist() == list(range(200))


class Random(Automaton[int]):
    """A random protocol over states 0..3: each tick has one to three outcomes, each moving
    to a state and sending up to two messages (0..2) out of FRONT or BACK; a receive moves by
    port and message, sometimes with two outcomes and a reply."""

    name = "random"

    def __init__(self, seed: int) -> None:
        import random

        rng = random.Random(seed)
        self.ticks = {
            s: [
                (
                    rng.randrange(4),
                    [
                        (rng.choice([Port.FRONT, Port.BACK]), rng.randrange(3))
                        for _ in range(rng.randrange(3))
                    ],
                )
                for _ in range(rng.choice([1, 1, 2, 3]))
            ]
            for s in range(4)
        }
        self.receives = {
            (s, p, m): [
                (rng.randrange(4), [(Port.FRONT, m)] if rng.random() < 0.2 else [])
                for _ in range(rng.choice([1, 1, 1, 2]))
            ]
            for s in range(4)
            for p in (Port.FRONT, Port.BACK)
            for m in range(3)
        }

    def initial(self) -> int:
        return 0

    def step(self, state: int, event: Event) -> Outcomes[int]:
        if isinstance(event, Tick):
            choices = self.ticks[state]
        elif isinstance(event, Receive) and isinstance(event.msg, int):
            choices = self.receives[(state, event.port, event.msg)]
        else:
            return stay(state)
        share = Fraction(1, len(choices))
        return tuple(
            Outcome(share, nxt, tuple(Send(port, msg) for port, msg in sends))
            for nxt, sends in choices
        )


@pytest.mark.parametrize("seed", range(24))
def test_both_cores_agree_on_random_protocols(seed: int) -> None:
    """Random protocols on rings and chains of 2 to 4, bounded or unbounded channels that
    overflow or drop, modules started together or one at a time, with and without rotations."""
    import random

    from protocol.network import Startup
    from specs.loop import chain

    rng = random.Random(1000 + seed)
    n = rng.choice([2, 3, 4])
    topology = ring(n) if rng.random() < 0.6 else chain(n)
    capacity = rng.choice([1, 2, 3])
    network = Network(capacity=capacity, overflow=rng.choice([Overflow.FAIL, Overflow.DROP]))
    startup = rng.choice([Startup.TOGETHER, Startup.INTERLEAVED])

    def make() -> System:
        return System(topology, Random(seed), network=network, startup=startup)

    props = [
        always("not all in 3", lambda v: not all(s == 3 for s in v.modules)),
        sometimes("module 0 in 2", lambda v: v.modules[0] == 2),
        deadlock("stuck"),
    ]
    bound = Bounds(max_states=rng.choice([500, 3000, 20_000]))
    assert_same(*both(make, props, bounds=bound))
    if topology == ring(n):  # rotations (a bound that stops the search may keep other orbits)
        symmetric, most = [props[0], props[2]], Bounds(max_states=20_000)
        one, other = make(), make()
        fast = explore(one, symmetric, core="numpy", symmetry=Symmetry(one), bounds=most)
        slow = explore(other, symmetric, core="python", symmetry=Symmetry(other), bounds=most)
        if fast.complete or slow.complete:
            assert_same_orbits(fast, slow)
        else:
            assert min(len(fast.graph), len(slow.graph)) >= 20_000  # not always the same
