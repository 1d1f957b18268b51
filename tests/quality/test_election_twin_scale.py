"""The election rows of the SPIN comparison (docs/findings.md, "SPIN side by side"), re-derived:
our model of the twin (`bench.spin.run.ours_model`: ids 1..N, rounds capped, hops saturating
at N + 2), "at most one leader" alone, the general partial-order reduction with and without
rotations. Each row's state count and verdict is the committed one; N = 6 and 7 take minutes
(`make test-long`)."""

from __future__ import annotations

import pytest

from bench.spin.run import ours_model
from protocol.checker import check
from specs.election import election_properties

ONE_LEADER = "at most one leader"

ROWS = [
    pytest.param(3, False, 769),
    pytest.param(3, True, 370),
    pytest.param(4, False, 10_881),
    pytest.param(4, True, 4_066),
    pytest.param(5, True, 48_101, marks=pytest.mark.slow),
    pytest.param(5, False, 159_494, marks=pytest.mark.slow),
    pytest.param(6, True, 683_787, marks=pytest.mark.long),
    pytest.param(7, True, 9_669_599, marks=pytest.mark.long),  # about ten CPU minutes
]


@pytest.mark.parametrize(("n", "rotations", "states"), ROWS)
def test_the_committed_row_holds_with_its_states(n: int, rotations: bool, states: int) -> None:
    props = [p for p in election_properties() if p.name == ONE_LEADER]
    result = check(ours_model(n, n), props, symmetry=rotations, reduction="por")
    assert result.complete
    assert result.discoveries[ONE_LEADER].status == "holds"
    assert result.states == states


def test_the_same_search_finds_the_clash_bit_bug() -> None:
    """Not blind: the twin's buggy variant violates the property under the same reduction."""
    props = [p for p in election_properties() if p.name == ONE_LEADER]
    result = check(ours_model(3, 3, "no-clash-bit"), props, symmetry=True, reduction="por")
    assert result.discoveries[ONE_LEADER].status == "violated"


@pytest.mark.parametrize(
    ("n", "states"),
    [(3, 1_882), (4, 47_617), pytest.param(5, 1_364_096, marks=pytest.mark.slow)],
)
def test_with_no_reduction_the_numpy_core_gives_the_committed_states(n: int, states: int) -> None:
    """The rows "ours, no reduction" of the table against SPIN: the numpy core expands them."""
    props = [p for p in election_properties() if p.name == ONE_LEADER]
    result = check(ours_model(n, n), props)
    assert result.complete and result.states == states
    assert result.discoveries[ONE_LEADER].status == "holds"
    assert result.exploration is not None and result.exploration.core == "numpy"
