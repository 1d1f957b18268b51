"""Exhaustive checks of the Itai–Rodeh election on rings of 2 to 6 modules (counts pinned).

The model is `specs.election.election` (relative rounds, clamped hop counts), over FIFO
links unless said otherwise. Counts are pinned with and without symmetry reduction under
the ring's rotations, so any change to the model shows.
"""

from __future__ import annotations

import pytest

from protocol.checker import Bounds, Symmetry, always, check, explore
from protocol.checker.markov import chain_of, fair_avoidance, probability
from protocol.checker.reduce import Abstracted
from protocol.election import Election, ElectionMsg, Rounds
from protocol.network import Network, Order
from specs.election import elected, election, election_abstraction
from specs.toys import ring

HOLDING = {
    "at most one leader",
    "a candidate remains",
    "live rounds differ by at most one",
    "ends with one leader who knows it",
    "a clash is detected",
    "a leader is elected",
}

# (modules, ids) -> states without symmetry, with symmetry, length of the perpetual-clash lasso
PINNED = {
    (2, 2): (26, 15, 4),
    (3, 2): (300, 104, 8),
    (4, 2): (2722, 697, 13),
    (5, 2): (22500, 4508, 19),
    (3, 3): (None, 261, 8),
    (4, 4): (None, 5141, 12),
}


@pytest.mark.parametrize(("n", "k"), sorted(PINNED))
def test_every_property_holds_with_pinned_state_counts(n: int, k: int) -> None:
    plain, reduced, _ = PINNED[(n, k)]
    system, props = election(n, ids=k)
    result = check(system, props, symmetry=True)
    assert result.complete and result.states == reduced and result.symmetry_order == n
    assert {d.name for d in result.discoveries.values() if d.ok} == HOLDING
    if plain is not None:
        assert check(system, props).states == plain


@pytest.mark.slow
def test_six_modules_hold_every_property_with_and_without_symmetry() -> None:
    system, props = election(6, ids=2)
    reduced = check(system, props, symmetry=True)
    assert reduced.states == 29748 and reduced.symmetry_order == 6
    assert {d.name for d in reduced.discoveries.values() if d.ok} == HOLDING
    assert check(system, props).states == 177865


@pytest.mark.parametrize(
    ("n", "k", "states"),
    [
        pytest.param(5, 5, 119732, marks=pytest.mark.slow),
        pytest.param(6, 6, 3367066, marks=pytest.mark.long),  # about eight minutes
    ],
)
def test_ids_from_one_to_n_hold_every_property_over_every_schedule(
    n: int, k: int, states: int
) -> None:
    result = check(*election(n, ids=k), symmetry=True)
    assert result.complete and result.states == states
    assert {d.name for d in result.discoveries.values() if d.ok} == HOLDING


@pytest.mark.parametrize(("n", "k"), sorted(PINNED))
def test_the_plain_eventually_fails_with_a_lasso_of_perpetual_clashes(n: int, k: int) -> None:
    # The checker treats draws as adversarial: equal ids can be drawn for ever. Correct.
    system, props = election(n, ids=k)
    found = check(system, props, symmetry=True).discoveries[
        "a leader is eventually elected (adversarial draws)"
    ]
    assert found.status == "violated" and found.trace is not None and found.trace.is_lasso
    assert len(found.trace) == PINNED[(n, k)][2]


@pytest.mark.parametrize(("n", "k"), [(2, 2), (3, 2), (3, 3), (4, 2)])
def test_with_probability_one_under_every_fair_scheduler_a_leader_is_elected(
    n: int, k: int
) -> None:
    system, _ = election(n, ids=k)
    chain = chain_of(explore(system, symmetry=Symmetry(system)))
    target = chain.states_where(elected)
    assert fair_avoidance(chain, target) is None
    assert probability(chain, target, objective="min", exact=True) == 1


@pytest.mark.parametrize("n", [2, 3, 4])
def test_on_fifo_links_round_numbers_add_no_state(n: int) -> None:
    with_rounds, props = election(n, ids=2)
    without, _ = election(n, ids=2, rounds=Rounds.NONE)
    counts = [check(m, props, symmetry=True).states for m in (with_rounds, without)]
    assert counts[0] == counts[1] == PINNED[(n, 2)][1]


def test_the_fifo_variant_is_correct_on_fifo_links_too() -> None:
    system, props = election(4, ids=4, rounds=Rounds.NONE)
    result = check(system, props, symmetry=True)
    assert {d.name for d in result.discoveries.values() if d.ok} == HOLDING


def test_with_round_numbers_the_election_is_correct_on_non_fifo_links() -> None:
    system, props = election(3, ids=2, order=Order.UNORDERED)
    result = check(system, props, symmetry=True)
    assert result.complete and result.states == 2066
    assert {d.name for d in result.discoveries.values() if d.ok} == HOLDING


def test_on_non_fifo_links_a_message_can_circle_the_ring_again_and_again() -> None:
    # Without the hop clamp: a message forwarded by modules with its id keeps circling while
    # the higher message that would end it is overtaken; hop counts grow without bound.
    system = Abstracted(
        ring(3),
        Election(size=3, ids=2),
        network=Network(order=Order.UNORDERED),
        ticks=False,
        wide=True,
        abstraction=election_abstraction(10**6),
    )

    def short_trips(view: object) -> bool:
        return all(
            m.hop_count <= 2 * 3 for _, _, m in view.in_flight() if isinstance(m, ElectionMsg)
        )

    found = check(
        system, [always("hops <= 2N", short_trips)], bounds=Bounds(max_states=20_000)
    ).discoveries["hops <= 2N"]
    assert found.status == "violated" and found.trace is not None
    assert len(found.trace) == 14


def test_actions_and_next_list_what_successors_lists() -> None:
    system, _ = election(3, ids=2)
    for key in explore(system).graph.keys:
        split = [(a, system.next(key, a)) for a in system.actions(key)]
        assert split == list(system.successors(key))
