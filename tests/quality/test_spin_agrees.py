"""SPIN and our checker agree on the Itai–Rodeh election, correct and buggy (issue 15).

The same model twice: `bench.spin.promela`'s Promela twin searched by SPIN (partial-order
reduction, COLLAPSE, exhaustive), and `bench.spin.run.ours_model` checked by
`protocol.checker.check` with and without rotations and partial-order reduction. Only
"at most one leader" is compared (the twin asserts nothing else). Runs where ``spin`` is on
PATH (``.ci/run`` installs it when it can); skipped elsewhere.
"""

from __future__ import annotations

import shutil

import pytest

from bench.spin.promela import promela
from bench.spin.run import ROUNDS, ours_model, spin, verdict_of_pan
from protocol.checker import check
from specs.election import election_properties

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
