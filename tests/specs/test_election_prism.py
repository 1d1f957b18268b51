"""The PRISM synchronous leader election case study, rebuilt from our automata.

Three independent sources must agree digit for digit: our checker's Markov analysis of
`specs.prism_sle.SyncElection`, the values Storm's exact engine computed on PRISM's own model
(`specs.prism_sle.PUBLISHED`, from the Quantitative Verification Benchmark Set), and the
closed form derived by hand (`specs.prism_sle.success_probability`).
"""

from __future__ import annotations

from fractions import Fraction

import pytest

from protocol.checker import Symmetry, explore
from protocol.checker.markov import chain_of, expected_reward, probability
from specs.election_analysis import rounds_closed_form, within_closed_form
from specs.prism_sle import (
    PUBLISHED,
    _elected,
    _round_started,
    analyse_sync,
    expected_rounds_closed_form,
    success_probability,
    sync_system,
)

OUR_STATES = {
    (3, 2): 66,
    (3, 3): 178,
    (3, 4): 386,
    (4, 2): 182,
    (4, 3): 722,
    (4, 4): 2102,
    (5, 2): 386,
    (5, 3): 2450,
    (5, 4): 9986,
}


@pytest.mark.parametrize(("n", "k"), sorted(PUBLISHED))
def test_expected_rounds_equal_the_published_prism_values_exactly(n: int, k: int) -> None:
    a = analyse_sync(n, k)
    assert a.expected_rounds == PUBLISHED[(n, k)] == expected_rounds_closed_form(n, k)
    assert a.states == OUR_STATES[(n, k)]


@pytest.mark.parametrize(("n", "k"), sorted(PUBLISHED))
def test_p_elected_within_l_rounds_is_one_minus_the_failure_to_the_l(n: int, k: int) -> None:
    # PRISM's "F<=L*(N+1) elected": rounds are independent trials of probability p.
    p = success_probability(n, k)
    assert analyse_sync(n, k).within == [1 - (1 - p) ** r for r in range(1, 6)]


@pytest.mark.parametrize(("n", "k"), [(3, 2), (4, 2), (3, 3)])
def test_one_scheduler_gives_what_every_scheduler_gives(n: int, k: int) -> None:
    # Deliveries inside one time slot go to different modules and commute: the minimum and
    # the maximum expected rounds over every scheduler are the one scheduler's number.
    system = sync_system(n, k)
    chain = chain_of(explore(system, symmetry=Symmetry(system)))
    target = chain.states_where(_elected)
    for objective in ("min", "max"):
        assert probability(chain, target, objective=objective, exact=True) == 1
        rounds = expected_reward(chain, target, _round_started, objective=objective)
        assert float(rounds) == pytest.approx(float(PUBLISHED[(n, k)]), abs=1e-9)
    assert analyse_sync(n, k, one_scheduler=True).expected_rounds == PUBLISHED[(n, k)]


def test_prism_succeeds_when_some_id_is_unique_not_only_the_maximum() -> None:
    # Three modules, two ids: some id is unique unless all agree (3/4); the maximum is unique
    # only when exactly one module drew 2 (3/8). The asynchronous algorithm needs the latter.
    assert success_probability(3, 2) == Fraction(3, 4)
    assert within_closed_form(3, 2, 1) == Fraction(3, 8)
    assert expected_rounds_closed_form(3, 2) == Fraction(4, 3)
    assert rounds_closed_form(3, 2) == Fraction(7, 3)  # Itai-Rodeh: some of the tied go on


def test_the_closed_form_counts_draws_with_no_singleton() -> None:
    # Four modules, three ids: no singleton when all agree (3) or two pairs (18), of 81.
    assert success_probability(4, 3) == 1 - Fraction(21, 81)
    assert success_probability(2, 5) == Fraction(4, 5)  # unique unless both agree
