"""Sampling the ring-size error: sound where the exact value is known, and why one schedule is.

The estimator is trusted on the paper's 6, 8 and 10 modules because (a) on FIFO links the
exact error is the same under every scheduler and both start-up modes, and (b) its seeded
95% intervals contain the exact values wherever those are computable.
"""

from __future__ import annotations

import random
from fractions import Fraction

import pytest

from protocol.checker import Symmetry, explore
from protocol.checker.markov import chain_of, probability
from protocol.network import Startup
from protocol.ringsize import SizeState
from specs.registry import SpecError
from specs.ringsize import ringsize_system, wrong_final_estimate
from specs.ringsize_sampling import run_once, sample_error, wilson

EXACT = {
    (3, 2): Fraction(1, 4),
    (4, 2): Fraction(11, 32),
    (4, 3): Fraction(35, 243),
    (5, 2): Fraction(293, 2048),
    (6, 2): Fraction(12763, 65536),
}


@pytest.mark.parametrize(
    "n",
    [3, 4, pytest.param(5, marks=pytest.mark.long)],  # 5: 244,451 states, two minutes
)
def test_interleaved_start_up_errs_exactly_as_often_under_every_scheduler(n: int) -> None:
    # Modules woken one at a time (or by a first message), min and max over all schedulers.
    system = ringsize_system(n, 2, startup=Startup.INTERLEAVED)
    chain = chain_of(explore(system, symmetry=Symmetry(system)))
    wrong = chain.states_where(wrong_final_estimate(n))
    both = [probability(chain, wrong, objective=o, exact=True) for o in ("min", "max")]
    assert both == [EXACT[(n, 2)]] * 2


@pytest.mark.parametrize(("n", "ids"), sorted(EXACT))
def test_a_wide_interval_contains_the_exact_error_and_the_95_percent_one_is_narrow(
    n: int, ids: int
) -> None:
    # A 95% interval misses one time in twenty by design: the test uses 99.9% (z = 3.29),
    # so that it fails when the sampler is biased, not when a seed is unlucky.
    e = sample_error(n, ids, runs=1500, seed=n * 10 + ids)
    lo, hi = wilson(e.wrong, e.runs, z=3.2905)
    assert lo <= float(EXACT[(n, ids)]) <= hi
    low95, high95 = e.interval
    assert lo < low95 and high95 < hi and high95 - low95 < 0.06


def test_one_id_is_always_wrong_and_two_modules_never() -> None:
    assert sample_error(5, 1, runs=50).wrong == 50
    assert sample_error(2, 1, runs=50).wrong == 0


def test_a_run_ends_quiet_with_every_module_started_and_agreeing() -> None:
    system = ringsize_system(7, 3, startup=Startup.INTERLEAVED)
    rng = random.Random(7)
    for _ in range(20):
        end, steps = run_once(system, rng, max_steps=20_000)
        estimates = {s.est for s in end.modules if isinstance(s, SizeState)}
        assert len(end.modules) == 7 and not end.in_flight()
        assert len(estimates) == 1 and 2 <= estimates.pop() <= 7
        assert steps >= 7  # every module started and sent at least once


def test_a_run_that_does_not_go_quiet_is_reported_not_counted() -> None:
    with pytest.raises(AssertionError, match="did not go quiet within 3 steps"):
        run_once(ringsize_system(6, 2, startup=Startup.INTERLEAVED), random.Random(0), max_steps=3)


def test_seeded_samples_are_reproducible() -> None:
    assert sample_error(5, 2, runs=100, seed=3).wrong == sample_error(5, 2, runs=100, seed=3).wrong


def test_the_wilson_interval_matches_hand_computed_values() -> None:
    assert wilson(0, 10) == pytest.approx((0.0, 0.27753), abs=1e-5)
    assert wilson(5, 10) == pytest.approx((0.23659, 0.76341), abs=1e-5)
    assert wilson(10, 10) == pytest.approx((0.72247, 1.0), abs=1e-5)
    # the estimate is inside its interval, the ends exact (floating point once put 10/10's
    # upper end at 1 - 1e-16, and `rolltrack sweep report` drew a negative error bar)
    for n in range(1, 300):
        assert wilson(0, n)[0] == 0.0 and wilson(n, n)[1] == 1.0, n
        for k in range(n + 1):
            lo, hi = wilson(k, n)
            assert lo <= k / n <= hi, (k, n)
    with pytest.raises(ValueError):
        wilson(3, 2)


def test_no_runs_is_refused() -> None:
    with pytest.raises(SpecError, match="at least 1 run"):
        sample_error(4, 2, runs=0)


@pytest.mark.parametrize(("n", "ids", "wrong"), [(6, 2, 385), (7, 2, 89), (8, 2, 123)])
def test_the_committed_table_cells_are_what_the_seeded_sampler_gives(
    n: int, ids: int, wrong: int
) -> None:
    # docs/findings.md, "Ring size on the paper's loops": python -m specs.ringsize_sampling
    assert sample_error(n, ids, runs=2000, seed=0).wrong == wrong
