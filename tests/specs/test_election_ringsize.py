"""The Itai–Rodeh ring size before the election: invariants, exact error, the quiet period.

Counts are pinned with and without symmetry reduction under rotations. The error
probabilities are exact fractions; for three modules the error is ``1/R^2`` by hand (the
only way to stay at estimate 2 is for all three modules to draw the same id).
"""

from __future__ import annotations

from fractions import Fraction

import pytest

from protocol.checker import check
from protocol.network import Order
from specs.ringsize import (
    quiet_properties,
    quiet_system,
    ringsize_error,
    ringsize_properties,
    ringsize_system,
    shortest_safe_quiet,
)

INVARIANTS = {"hops <= est <= N", "estimates agree when the ring is quiet", "ends quiet"}

# modules -> states without symmetry, with symmetry, shortest wrong-estimate witness (R = 2)
PINNED = {2: (28, 17, None), 3: (728, 248, 6), 4: (20718, 5260, 8)}

ERRORS = {
    (3, 2): Fraction(1, 4),
    (3, 3): Fraction(1, 9),
    (3, 4): Fraction(1, 16),
    (4, 2): Fraction(11, 32),
    (4, 3): Fraction(35, 243),
    (5, 2): Fraction(293, 2048),
}


@pytest.mark.parametrize("n", sorted(PINNED))
def test_hops_est_bounds_and_agreement_at_quiescence_hold(n: int) -> None:
    plain, reduced, witness = PINNED[n]
    system = ringsize_system(n, 2)
    result = check(system, ringsize_properties(n), symmetry=True)
    assert result.states == reduced and result.symmetry_order == n
    assert {d.name for d in result.discoveries.values() if d.status == "holds"} == INVARIANTS
    wrong = result.discoveries["a wrong final estimate"]
    if witness is None:  # two modules start at the right estimate
        assert wrong.status == "violated"
    else:
        assert wrong.status == "witnessed" and wrong.trace is not None
        assert len(wrong.trace) == witness
    assert check(system, ringsize_properties(n)).states == plain


@pytest.mark.slow
def test_five_modules_hold_the_invariants_over_every_schedule() -> None:
    _invariants_hold_with_pinned_count(5, states=244084, witness=10)


@pytest.mark.long
def test_six_modules_hold_the_invariants_over_every_schedule() -> None:
    _invariants_hold_with_pinned_count(6, states=4897811, witness=12)  # about six minutes


def _invariants_hold_with_pinned_count(n: int, *, states: int, witness: int) -> None:
    result = check(ringsize_system(n, 2), ringsize_properties(n), symmetry=True)
    assert result.complete and result.states == states
    assert {d.name for d in result.discoveries.values() if d.status == "holds"} == INVARIANTS
    wrong = result.discoveries["a wrong final estimate"]
    assert wrong.status == "witnessed" and wrong.trace is not None
    assert len(wrong.trace) == witness


@pytest.mark.parametrize(("n", "ids"), sorted(ERRORS))
def test_the_probability_of_a_wrong_final_estimate_is_exact(n: int, ids: int) -> None:
    error = ringsize_error(n, ids)
    assert error.low == error.high == ERRORS[(n, ids)]


@pytest.mark.parametrize("ids", [1, 2, 3, 4])
def test_three_modules_end_too_small_exactly_when_all_drew_the_same_id(ids: int) -> None:
    assert ringsize_error(3, ids).high == Fraction(1, ids**2)


def test_two_modules_are_never_wrong_and_one_id_is_always_wrong_beyond_two() -> None:
    assert ringsize_error(2, 1).high == 0
    assert [ringsize_error(n, 1).high for n in (3, 4, 5)] == [1, 1, 1]


@pytest.mark.parametrize("n", [3, 4])
def test_on_fifo_links_every_scheduler_gives_the_same_error(n: int) -> None:
    every = ringsize_error(n, 2, one_scheduler=False)
    assert every.low == every.high == ERRORS[(n, 2)]


def test_on_non_fifo_links_three_modules_still_err_a_quarter_of_the_time() -> None:
    error = ringsize_error(3, 2, order=Order.UNORDERED)
    assert error.low == error.high == Fraction(1, 4)


@pytest.mark.slow
def test_six_modules_with_two_ids_err_with_probability_12763_over_65536() -> None:
    assert ringsize_error(6, 2).high == Fraction(12763, 65536)


@pytest.mark.slow
def test_five_modules_with_three_ids_err_with_probability_18131_over_531441() -> None:
    assert ringsize_error(5, 3).high == Fraction(18131, 531441)


@pytest.mark.parametrize(
    ("deadline", "safe", "counterexample"), [(0, 1, 0), (1, 4, 11), (2, 7, 14)]
)
def test_three_modules_need_a_quiet_period_of_n_times_d_plus_one_ticks(
    deadline: int, safe: int, counterexample: int
) -> None:
    assert shortest_safe_quiet(3, 2, deadline=deadline) == (safe, counterexample)


@pytest.mark.long
def test_four_modules_need_a_quiet_period_of_n_times_d_plus_one_ticks_too() -> None:
    assert shortest_safe_quiet(4, 2, deadline=1) == (5, 21)  # about two minutes


def test_two_modules_may_decide_after_one_quiet_tick_whatever_the_delay() -> None:
    assert [shortest_safe_quiet(2, 2, deadline=d)[0] for d in (0, 1, 2)] == [1, 1, 1]


def test_with_a_safe_quiet_period_every_module_decides_and_never_changes_its_mind() -> None:
    result = check(quiet_system(3, 2, quiet=4, deadline=1), quiet_properties(3), symmetry=True)
    assert result.states == 2564
    assert all(d.status == "holds" for d in result.discoveries.values())


def test_one_tick_short_a_module_decides_a_size_that_later_grows() -> None:
    result = check(quiet_system(3, 2, quiet=3, deadline=1), quiet_properties(3), symmetry=True)
    found = result.discoveries["a decided size is final"]
    assert found.status == "violated" and found.trace is not None and len(found.trace) == 11
