"""SPIN and our checker agree on Itai–Rodeh election and on NOTALOOP loop detection, correct
and buggy (issue 15).

The same model twice: `bench.spin.promela`'s Promela twin searched by SPIN (partial-order
reduction, COLLAPSE, exhaustive), and `bench.spin.run.ours_model` checked by
`protocol.checker.check` with and without rotations and partial-order reduction. Only
"at most one leader" is compared (the twin asserts nothing else).

Loop detection: `bench.spin.loop_promela`'s twin of the registered ``loop`` model on static
chains and rings (paper reading, fixed reading, the known-buggy variants that show without
topology changes), "no false loop" (`always`) and "a module declares a loop" (`sometimes`);
the twin's whole state space is ours, state for state; and two deliberately wrong twins
disagree with us, so the comparison can fail. Runs where ``spin`` is on PATH (``.ci/run``
installs it when it can); skipped elsewhere.
"""

from __future__ import annotations

import shutil

import pytest

from bench.spin.loop_promela import model as loop_model
from bench.spin.loop_promela import parse_topology, property_of, system_of
from bench.spin.loop_promela import promela as loop_promela
from bench.spin.promela import promela
from bench.spin.run import ROUNDS, ours_model, spin, spin_loop, verdict_of_pan
from protocol.checker import check
from protocol.hormone import Hormone
from specs.election import election_properties
from specs.loop_models import LoopConfig
from specs.registry import build

pytestmark = [
    pytest.mark.spin,
    pytest.mark.skipif(shutil.which("spin") is None, reason="SPIN is not installed"),
    pytest.mark.skipif(shutil.which("gcc") is None, reason="no C compiler for the verifier"),
]

CASES = [
    ("correct", "holds"),
    ("no-clash-bit", "violated"),
    # Wrong hop sizes break other properties, not this one at N = 3, K = 2, three rounds;
    # agreeing here also says SPIN's channels of N never filled (the nfull assertion).
    ("hop-size-minus-one", "holds"),
    ("hop-size-plus-one", "holds"),
]


def ours_verdicts(n: int, k: int, variant: str) -> set[str]:
    props = [p for p in election_properties() if p.name == "at most one leader"]
    verdicts = set()
    for symmetry in (False, True):
        for reduction in (None, "por"):
            result = check(ours_model(n, k, variant), props, symmetry=symmetry, reduction=reduction)
            verdicts.add(str(result.discoveries["at most one leader"].status))
    return verdicts


@pytest.mark.parametrize(("variant", "expected"), CASES)
def test_spin_and_rolltrack_agree(variant: str, expected: str) -> None:
    for reduce in (True, False):  # SPIN's reduction keeps the verdict too
        theirs = spin(3, 2, variant, seconds=120, memory_mb=512, optimise="-O0", reduce=reduce)
        assert theirs.verdict == expected, theirs
        assert theirs.states is not None and theirs.states > 0
    assert ours_verdicts(3, 2, variant) == {expected}


def test_the_twin_is_generated_for_each_size_and_variant() -> None:
    text = promela(4, 3, "no-clash-bit", rounds=ROUNDS)
    assert text.count("active proctype") == 4
    assert "#define K 3" in text and "forward(OUT, r, i, h, b)" in text
    assert "forward(OUT, r, i, h, 1)" in promela(3, 2)


def test_pan_reports_that_are_not_verdicts_are_incomplete() -> None:
    assert verdict_of_pan("pan:1: assertion violated (leaders<=1) (at depth 9)") == "violated"
    assert verdict_of_pan("State-vector 108 byte, depth reached 131, errors: 0") == "holds"
    truncated = "error: max search depth too small\nState-vector 1, errors: 0"
    assert verdict_of_pan(truncated) == "incomplete: depth truncated"
    assert verdict_of_pan("pan: reached -DMEMLIM bound") == "incomplete: memory cap"
    full = "pan:1: assertion violated !(nfull(q1)) (at depth 5)"
    assert verdict_of_pan(full).startswith("incomplete")
    assert verdict_of_pan("Warning: Search not completed\nerrors: 0").startswith("incomplete")


# -- NOTALOOP loop detection (bench/spin/loop_promela.py) -----------------------------------------
LOOP_CASES = [
    # The paper's reading on a chain: a forwarder drops a hormone carrying the number it sent
    # last, so when the BK end draws the same number twice the countdown runs out: both tools
    # must find the false loop. The fixed reading holds.
    ("chain:3", "paper", "no-false-loop", "violated"),
    ("chain:3", "fixed", "no-false-loop", "holds"),
    ("chain:4", "paper", "no-false-loop", "violated"),
    ("chain:4", "fixed", "no-false-loop", "holds"),
    # Known-buggy variants of the fixed reading (specs.loop_variants), on the chains that show
    # them (wrong-port needs 4 modules: on 3 it holds, and both must say so).
    ("chain:3", "short-timeout", "no-false-loop", "violated"),
    ("chain:3", "wrong-reset", "no-false-loop", "violated"),
    ("chain:4", "wrong-port", "no-false-loop", "violated"),
    ("chain:3", "wrong-port", "no-false-loop", "holds"),
    # On the rolling ring every module is on the loop and declares it (our `sometimes`).
    ("ring:3", "paper", "declares-loop", "witnessed"),
    ("ring:4", "fixed", "declares-loop", "witnessed"),
    ("ring:3", "paper", "no-false-loop", "holds"),
]


def ours_loop_verdicts(topology: str, reading: str, prop: str, delay: int) -> set[str]:
    built = loop_model(parse_topology(topology), reading, delay=delay)
    wanted = property_of(built, prop)
    verdicts = set()
    for symmetry in (False, True):
        for reduction in (None, "por"):
            result = check(built.system, [wanted], symmetry=symmetry, reduction=reduction)
            verdicts.add(str(result.discoveries[wanted.name].status))
    return verdicts


@pytest.mark.parametrize("delay", [1, 2])
@pytest.mark.parametrize(("topology", "reading", "prop", "expected"), LOOP_CASES)
def test_spin_and_rolltrack_agree_on_loop_detection(
    topology: str, reading: str, prop: str, expected: str, delay: int
) -> None:
    for reduce in (True, False):
        theirs = spin_loop(
            topology,
            reading,
            prop,
            delay=delay,
            seconds=120,
            memory_mb=512,
            optimise="-O0",
            reduce=reduce,
        )
        assert theirs.verdict == expected, theirs
    assert ours_loop_verdicts(topology, reading, prop, delay) == {expected}


STATE_SPACES = [
    ("chain:3", "paper", 2, 2, 1),
    ("chain:4", "fixed", 1, 2, 1),
    ("chain:4", "wrong-reset", 2, 2, 1),  # isInLoop is only written here: spin -o2 keeps it
    ("ring:4", "paper", 1, 2, 1),
    ("0.B-1.F 1.B-2.F 2.B-3.B", "paper", 1, 2, 1),  # a mis-oriented end: FT&BK for the paper
    ("0.B-1.F 1.B-2.B 2.F-0.F", "fixed", 2, 2, 1),  # a mis-oriented cycle
    ("chain:4", "fixed", 1, 3, 2),  # R = 3, two numbers remembered: fresh among 3 - 2
    ("chain:4", "paper", 2, 3, 2),
]


@pytest.mark.parametrize(("topology", "reading", "delay", "numbers", "memory"), STATE_SPACES)
def test_the_loop_twin_has_our_state_space(
    topology: str, reading: str, delay: int, numbers: int, memory: int
) -> None:
    """With no property and no reduction, pan stores exactly our reachable states: one Promela
    state per `System` state (same atomic steps, same counters, same channel contents)."""
    theirs = spin_loop(
        topology,
        reading,
        None,
        delay=delay,
        seconds=120,
        memory_mb=512,
        optimise="-O0",
        reduce=False,
        numbers=numbers,
        memory=memory,
    )
    assert theirs.verdict == "holds", theirs  # no assertion failed (no channel filled)
    built = loop_model(
        parse_topology(topology), reading, delay=delay, numbers=numbers, memory=memory
    )
    assert theirs.states == check(built.system, []).states


@pytest.mark.parametrize(
    ("topology", "reading", "mutation", "wrong"),
    [
        ("chain:3", "paper", "forward-repeats", "holds"),  # ours: violated
        ("chain:3", "fixed", "late-deadline", "violated"),  # ours: holds
    ],
)
def test_a_wrong_twin_disagrees(topology: str, reading: str, mutation: str, wrong: str) -> None:
    """The comparison can fail: a twin that forwards repeated numbers misses the paper's false
    loop; one whose ticks ignore the deadline finds a false loop in the fixed reading."""
    theirs = spin_loop(
        topology,
        reading,
        "no-false-loop",
        seconds=120,
        memory_mb=512,
        optimise="-O0",
        mutation=mutation,
    )
    assert theirs.verdict == wrong, theirs
    assert ours_loop_verdicts(topology, reading, "no-false-loop", 1) == {
        "holds" if wrong == "violated" else "violated"
    }


def test_the_loop_twin_is_generated_from_our_model() -> None:
    chain3 = system_of(loop_model(parse_topology("chain:3"), "paper", delay=2))
    text = loop_promela(chain3, "no-false-loop")
    assert isinstance(chain3.automaton, Hormone)
    assert "#define D 2" in text and f"#define T {chain3.automaton.timeout}" in text
    assert (
        "assert(!(isInLoop[0] || isInLoop[1] || isInLoop[2]))" in text
    )  # all three are off the loop
    assert "if :: x = 0 :: x = 1 fi" in text  # the paper draws from all R numbers
    fixed = loop_promela(system_of(loop_model(parse_topology("chain:3"), "fixed")))
    assert ":: !(sent[0] == 0) -> x = 0" in fixed  # the fix draws a fresh number
    ring3 = system_of(loop_model(parse_topology("ring:3"), "paper"))
    assert "assert(" not in loop_promela(ring3, "no-false-loop").split("age(c0);")[-1]
    assert "isInLoop[0] || isInLoop[1] || isInLoop[2]" in loop_promela(ring3, "declares-loop")
    changing = build("loop", LoopConfig(modules=3, changes=1)).system
    with pytest.raises(ValueError, match="topology changes"):
        loop_promela(changing)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="states no"):
        property_of(loop_model(parse_topology("chain:3"), "paper"), "declares-loop")


def test_pan_reports_of_the_loop_twin() -> None:
    failed = (
        "pan:1: assertion violated  !(((isInLoop[0]||isInLoop[1])||isInLoop[2])) (at depth 128)"
    )
    assert verdict_of_pan(failed, mark="isInLoop[") == "violated"
    assert (
        verdict_of_pan(failed, mark="isInLoop[", found="witnessed", clean="violated") == "witnessed"
    )
    clean = "State-vector 64 byte, depth reached 277, errors: 0"
    assert (
        verdict_of_pan(clean, mark="isInLoop[", found="witnessed", clean="violated") == "violated"
    )
    full = "pan:1: assertion violated !(nfull(c2)) (at depth 5)"
    assert verdict_of_pan(full, mark="isInLoop[").startswith("incomplete")
