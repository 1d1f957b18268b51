"""Both state stores catch the same bugs with the same shortest counterexamples.

Checked through the public `protocol.checker.check` (its ``store`` argument), safety and
liveness properties together, on registered models with a known bug: each store finds the
bug, and they agree on every verdict, trace (keys, actions, probabilities, loop start),
state and transition count and depth. A safety counterexample is shortest: the search bounded
one step short of it finds no violation, and bounded at its length finds one.
"""

from __future__ import annotations

import argparse

import pytest

from protocol.checker import Bounds, Kind, Property, Result, check, explore
from protocol.checker.store import STORES, FlatStore, ObjectStore
from protocol.checker.trace import Trace
from protocol.system import System
from specs.commands import check as check_command
from specs.commands.models import build_model

BUGGY = [
    "election -n 3 --variant no-clash-bit",  # two leaders: a safety violation
    "election -n 3 --variant no-rounds-non-fifo",
    "mutex --variant naive",  # both in the critical section
    "loop -n 4 --changes 0 --variant wrong-port",  # a false loop, and a lasso
    "loop -n 3 --changes 1 --variant no-number",  # caught by a liveness property only
]


def build(argv: str) -> tuple[System, list[Property]]:
    """The model ``rolltrack check ARGV`` builds, with all its properties."""
    parser = argparse.ArgumentParser()
    check_command.register(parser.add_subparsers(dest="command"))
    built = build_model(parser.parse_args(["check", *argv.split()]))
    return built.system, list(built.properties)


def steps(trace: Trace | None) -> tuple[object, ...] | None:
    if trace is None:
        return None
    return (trace.loop_start, *((s.action, s.probability, s.key) for s in trace.steps))


def verdicts(result: Result) -> dict[str, tuple[object, ...]]:
    return {
        name: (d.kind, d.status, d.detail, steps(d.trace)) for name, d in result.discoveries.items()
    }


@pytest.mark.parametrize("argv", BUGGY)
def test_both_stores_catch_the_bug_with_the_same_traces(argv: str) -> None:
    system, props = build(argv)
    results = {store: check(system, props, store=store) for store in STORES}
    old, new = results["object"], results["flat"]
    assert old.exploration is not None and new.exploration is not None
    assert isinstance(old.exploration.graph.store, ObjectStore)
    assert isinstance(new.exploration.graph.store, FlatStore)
    assert old.violations, f"{argv}: the bug went unnoticed"
    assert verdicts(new) == verdicts(old)
    assert (new.states, new.transitions, new.depth, new.complete) == (
        old.states,
        old.transitions,
        old.depth,
        True,
    )


@pytest.mark.parametrize("argv", BUGGY[:4])
@pytest.mark.parametrize("store", STORES)
def test_a_safety_counterexample_is_shortest(argv: str, store: str) -> None:
    system, props = build(argv)
    result = check(system, props, store=store)
    named = {p.name: p for p in props}
    found = [d for d in result.violations if d.kind is Kind.ALWAYS and d.name in named]
    assert found
    for d in found:
        assert d.trace is not None
        prop = named[d.name]
        short = explore(system, [prop], bounds=Bounds(max_depth=len(d.trace) - 1), store=store)
        assert prop.name not in short.discoveries
        enough = explore(system, [prop], bounds=Bounds(max_depth=len(d.trace)), store=store)
        assert enough.discoveries[prop.name].status == "violated"
        assert steps(enough.discoveries[prop.name].trace) == steps(d.trace)


def test_check_refuses_an_unknown_store() -> None:
    system, props = build("mutex")
    with pytest.raises(ValueError, match="unknown state store 'disk'"):
        check(system, props, store="disk")
