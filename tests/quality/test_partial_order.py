"""Partial-order reduction (`protocol.checker.por`) keeps every safety verdict of every model.

On each model of the suite (toys, loop detection and its variants, AC, ring size, election
and its variants, recovery, modes, the controller: small sizes), with and without symmetry:
the same verdicts, the same set of combinations of property values over reachable states,
never more states, and every trace found under the reduction replays on the full model. The
shortest counterexample of the reduced graph can be longer than the model's (an invisible
action of another module may be explored first): the test asserts it is never shorter and
records where it is longer. Mutants of the reduction (no proviso, a wrong dependency, a
visible action taken as invisible) each miss a violation, deterministically.
"""

from __future__ import annotations

import argparse
from collections.abc import Hashable
from typing import Any

import pytest

from protocol.automaton import Automaton, AutomatonError, Event, Outcomes, Receive, Tick, stay
from protocol.automaton import Send as SendEffect
from protocol.checker import ReductionError, Result, always, check, eventually, explore, sometimes
from protocol.checker.model import OVERFLOW
from protocol.checker.por import Footprint, PartialOrder
from protocol.checker.properties import Kind, Property, Reads
from protocol.checker.trace import Trace, replay
from protocol.network import Network
from protocol.system import CRASHED, System
from protocol.topology import Port, Topology
from sim.cli import main
from specs.commands import check as check_command
from specs.commands.models import build_model

MODELS = [
    "token-ring -n 4",
    "token-ring -n 3 --variant duplicating",
    "mutex",
    "mutex --variant naive",
    "mutex --variant deferring",
    "coins -n 3",
    "loop -n 3",
    "loop -n 3 --variant no-number",
    "loop -n 3 --variant short-timeout",
    "loop -n 3 --variant wrong-port",
    "loop -n 3 --variant wrong-reset",
    "ac -n 3",
    "ringsize -n 3",
    "election -n 3",
    "election -n 4",
    "election -n 3 --variant no-clash-bit",
    "election -n 3 --variant hop-size-minus-one",
    "election -n 3 --variant hop-size-plus-one",
    "recovery",
    "modes -n 2",
    "controller -n 2",
]


def build(argv: str) -> tuple[System, list[Property]]:
    """The model ``rolltrack check ARGV`` builds, with its safety properties."""
    parser = argparse.ArgumentParser()
    check_command.register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["check", *argv.split()])
    built = build_model(args)
    return built.system, [p for p in built.properties if not p.kind.liveness]


def labels(result: Result, props: list[Property]) -> set[tuple[bool, ...]]:
    """Every combination of safety-property values met in a reachable state."""
    assert result.exploration is not None
    exp = result.exploration
    safety = [p for p in props if p.kind in (Kind.ALWAYS, Kind.SOMETIMES)]
    return {tuple(p(exp.model.view(k)) for p in safety) for k in exp.graph.keys if k != OVERFLOW}


def assert_real(system: System, trace: Trace, symmetric: bool) -> None:
    """Each step of ``trace`` is a step of the full model (up to symmetry)."""
    from protocol.checker import Symmetry

    sym = Symmetry(system) if symmetric else None
    targets = [s.key if sym is None else sym.canonical(s.key) for s in trace.steps[1:]]
    steps = replay(system, trace.steps[0].key, targets, sym)
    assert len(steps) == len(trace.steps) - 1


LONGER: dict[str, list[tuple[str, int, int]]] = {}
"""Where the reduced graph's shortest trace is longer (model -> property, full, reduced)."""


@pytest.mark.parametrize("symmetric", [False, True], ids=["plain", "symmetry"])
@pytest.mark.parametrize("argv", MODELS)
def test_the_reduction_keeps_every_safety_verdict(argv: str, symmetric: bool) -> None:
    system, props = build(argv)
    full = check(system, props, symmetry=symmetric)
    reduced = check(system, props, symmetry=symmetric, reduction="por")
    assert full.complete and reduced.complete
    assert {k: d.status for k, d in reduced.discoveries.items()} == {
        k: d.status for k, d in full.discoveries.items()
    }
    assert labels(reduced, props) == labels(full, props)
    assert reduced.states <= full.states
    for name, found in reduced.discoveries.items():
        if found.trace is None:
            continue
        shortest = full.discoveries[name].trace
        assert shortest is not None
        assert_real(system, found.trace, symmetric)
        assert len(found.trace) >= len(shortest)
        if len(found.trace) > len(shortest):
            LONGER.setdefault(argv, []).append((name, len(shortest), len(found.trace)))


def test_the_election_of_four_is_reduced_and_keeps_its_shortest_traces() -> None:
    """The pinned numbers of the findings (docs/findings.md, Partial-order reduction)."""
    system, props = build("election -n 4")
    leader = [p for p in props if p.name == "at most one leader"]
    assert check(system, leader).states == 20_392
    assert check(system, leader, reduction="por").states == 10_690
    assert check(system, leader, symmetry=True).states == 5_141
    assert check(system, leader, reduction="por", symmetry=True).states == 3_371
    full, reduced = check(system, props), check(system, props, reduction="por")
    assert (full.states, reduced.states) == (20_392, 19_529)
    for name, found in reduced.discoveries.items():
        if found.trace is not None:
            assert len(found.trace) == len(full.discoveries[name].trace or [])


# -- mutants -----------------------------------------------------------------------------------
class Role(Automaton[tuple[str, int]]):
    """Modules with a role in their state (set by explicit initial states).

    ``spin`` toggles 0/1 on every tick (for ever); ``once`` goes 0 -> 1 on a tick; ``send``
    sends one message out of BACK on each of its first two ticks.
    """

    def initial(self) -> tuple[str, int]:
        return ("once", 0)

    def step(self, state: tuple[str, int], event: Event) -> Outcomes[tuple[str, int]]:
        role, x = state
        if isinstance(event, Tick):
            if role == "spin":
                return stay((role, 1 - x))
            if role == "once":
                return stay((role, 1))
            if role == "send" and x < 2:
                return stay((role, x + 1), SendEffect(Port.BACK, "m"))
        if isinstance(event, Receive):
            return stay(state)
        return stay(state)


def _once_done(state: Any) -> Hashable:
    return state[1] if isinstance(state, tuple) and state[0] == "once" else None


class NoProviso(PartialOrder):
    proviso = False


class ChannelsCommute(PartialOrder):
    """A wrong dependency: only module states conflict (capacity and channels ignored)."""

    def dependent(self, i: int, j: int, f: Footprint, g: Footprint) -> bool:
        mods = {t for t in f.reads | f.writes if t[0] == "m"}
        other = {t for t in g.reads | g.writes if t[0] == "m"}
        return i == j or bool(mods & other)


class AllInvisible(PartialOrder):
    """A visible action taken as invisible."""

    def visible(self, vec: list[int], action: Any, branches: Any) -> bool:
        return False


def _status(system: System, props: list[Property], por: type[PartialOrder] | None) -> str:
    reduction = None if por is None else por(system, props)
    result = check(system, props, reduction=reduction)
    return {k: d.status for k, d in result.discoveries.items()}.__repr__()


def test_dropping_the_proviso_ignores_a_module_for_ever() -> None:
    # Module 0 spins invisibly for ever; module 1's one tick breaks the property. Without
    # the proviso the spinner's 2-cycle is closed by ample sets alone and module 1 never moves.
    system = System(Topology.parse("n=2"), Role(), initial=[(("spin", 0), ("once", 0))])
    props = [
        always(
            "once never done",
            lambda v: not _once_done(v.modules[1]),
            reads=Reads(modules=_once_done),
        )
    ]
    full = _status(system, props, None)
    assert "violated" in full
    assert _status(system, props, PartialOrder) == full
    assert _status(system, props, NoProviso) != full


def test_a_wrong_dependency_misses_an_overflow() -> None:
    # A sender ticks twice into a channel of capacity 1 toward a crashed module (which only
    # swallows messages). Sending again before the delivery overflows; a dependency that
    # lets the delivery commute with the send explores only the delivery first.
    system = System(
        Topology.parse("0.B-1.F"),
        Role(),
        network=Network(capacity=1),
        initial=[(("send", 0), CRASHED)],
    )
    props = [always("anything", lambda v: True, reads=Reads())]
    full = _status(system, props, None)
    assert "channel capacity" in full
    assert _status(system, props, PartialOrder) == full
    assert "channel capacity" not in _status(system, props, ChannelsCommute)


def test_a_visible_action_taken_as_invisible_misses_a_state() -> None:
    # Two modules each tick once: the state where only the second has ticked breaks the
    # property, and only the order "second first" reaches it.
    system = System(Topology.parse("n=2"), Role(), initial=[(("once", 0), ("once", 0))])
    props = [
        always(
            "not only the second",
            lambda v: not (v.modules[0][1] == 0 and v.modules[1][1] == 1),
            reads=Reads(modules=lambda s: s),
        )
    ]
    full = _status(system, props, None)
    assert "violated" in full
    assert _status(system, props, PartialOrder) == full
    assert _status(system, props, AllInvisible) != full


# -- refusals and declarations -----------------------------------------------------------------
def test_liveness_is_refused_with_the_reason() -> None:
    system = System(Topology.parse("n=2"), Role())
    props = [eventually("done", lambda v: True)]
    with pytest.raises(ReductionError, match="safety only"):
        check(system, props, reduction="por")


def test_a_subclass_that_changes_successors_without_footprints_is_refused() -> None:
    class Odd(System):
        def successors(self, key: Any) -> Any:
            return super().successors(key)

    with pytest.raises(ReductionError, match="declares no footprints"):
        PartialOrder(Odd(Topology.parse("n=2"), Role()), [])


def test_a_property_that_declares_nothing_reduces_nothing() -> None:
    system = System(Topology.parse("n=3"), Role(), initial=[(("once", 0),) * 3])
    blind = [always("anything", lambda v: True)]
    declared = [always("anything", lambda v: True, reads=Reads())]
    assert check(system, blind, reduction="por").states == check(system, blind).states == 8
    # One order of the three ticks (a done module's tick is a self-loop, which the proviso
    # passes over for the tick of a module not done yet): 4 of 8.
    assert check(system, declared, reduction="por").states == 4


def test_an_automaton_that_sends_where_it_declared_not_is_an_error() -> None:
    class Liar(Role):
        sends_on = frozenset({Port.FRONT})

    system = System(Topology.parse("0.B-1.F"), Liar(), initial=[(("send", 0), ("once", 0))])
    with pytest.raises(AutomatonError, match="declares sends_on"):
        explore(system)


def test_the_cli_refuses_por_with_liveness_in_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", "loop", "-n", "3", "--reduction", "por"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "safety only" in err and "--safety-only" in err
    assert main(["check", "election", "-n", "3", "--reduction", "por", "--safety-only"]) == 0
    assert "por: ample sets in" in capsys.readouterr().out


def test_a_reduced_trace_can_be_longer_than_the_shortest() -> None:
    # Module 0 spins invisibly, module 1's tick breaks the property. The ample set {spin} is
    # explored first, so the violation is found one step later than the shortest: a real
    # trace, not a shortest one (on the suite's models the lengths happen to agree).
    system = System(Topology.parse("n=2"), Role(), initial=[(("spin", 0), ("once", 0))])
    props = [
        always(
            "once never done",
            lambda v: not _once_done(v.modules[1]),
            reads=Reads(modules=_once_done),
        )
    ]
    full = check(system, props).discoveries["once never done"]
    reduced = check(system, props, reduction="por").discoveries["once never done"]
    assert full.trace is not None and reduced.trace is not None
    assert (len(full.trace), len(reduced.trace)) == (1, 2)
    assert_real(system, reduced.trace, False)


def test_an_action_without_a_footprint_is_expanded_fully() -> None:
    from protocol.checker.por import Vocabulary

    class Unknown(System):
        def por_vocabulary(self) -> Vocabulary:
            return Vocabulary()

    system = Unknown(Topology.parse("n=3"), Role(), initial=[(("once", 0),) * 3])
    declared = [always("anything", lambda v: True, reads=Reads())]
    assert check(system, declared, reduction="por").states == check(system, declared).states == 8


def environment_system(broadcast: bool) -> System:
    """A chain of three Roles with a crash, a reading and a command, starting one by one
    (also the fast path's model: `tests/protocol/test_fast_path.py`)."""
    from protocol.network import Environment, Startup

    env = Environment(
        crash=(0, 1),
        crashes=1,
        readings=("x",),
        senses=1,
        commands=("go",),
        command_budget=1,
        broadcast=broadcast,
    )
    return System(
        Topology.parse("0.B-1.F 1.B-2.F"), Role(), environment=env, startup=Startup.INTERLEAVED
    )


@pytest.mark.parametrize("broadcast", [True, False])
def test_environment_actions_and_interleaved_starts_keep_the_verdicts(broadcast: bool) -> None:
    system = environment_system(broadcast)
    props = [
        always(
            "module 2 never done",
            lambda v: _once_done(v.modules[2]) != 1,
            reads=Reads(modules=_once_done),
        ),
        sometimes(
            "someone crashed",
            lambda v: CRASHED in v.modules,
            reads=Reads(modules=lambda s: s is CRASHED),
        ),
    ]
    full, reduced = check(system, props), check(system, props, reduction="por")
    assert {k: d.status for k, d in reduced.discoveries.items()} == {
        k: d.status for k, d in full.discoveries.items()
    }
    assert labels(reduced, props) == labels(full, props)
    # Budgets shared by every crash, reading and command couple the modules: nothing to gain.
    assert reduced.states <= full.states
