"""Rings too big to explore (up to 16 modules): Hypothesis schedules and seeded simulation.

The same named properties as the exhaustive checks: every `always` one is an invariant
after each step; a leader must be elected (and the ring go quiet) by the end of a fair
completion in which the draws follow their probabilities.
"""

from __future__ import annotations

import pytest
from hypothesis import settings

from protocol.checker.hypothesis import model_machine
from protocol.checker.properties import Kind, eventually
from protocol.checker.simulate import simulate
from protocol.network import Startup
from specs.election import elected, election_properties, election_system
from specs.ringsize import ringsize_properties, ringsize_system

LATE = Startup.INTERLEAVED  # modules start when the scheduler says: one draw at a time


def _election_props() -> list:
    safety = [p for p in election_properties() if p.kind is Kind.ALWAYS]
    return [*safety, eventually("a leader is elected", elected)]


def _ringsize_props(n: int) -> list:
    safety = [p for p in ringsize_properties(n) if p.kind is Kind.ALWAYS]
    quiet = eventually("the ring goes quiet", lambda v: not v.in_flight())
    return [*safety, quiet]


TestElection8 = model_machine(
    lambda: election_system(8, startup=LATE), _election_props(), completion=2000, name="Election8"
).TestCase
TestElection8.settings = settings(TestElection8.settings, max_examples=15, stateful_step_count=40)

TestElection16 = model_machine(
    lambda: election_system(16, startup=LATE), _election_props(), completion=6000, name="Election16"
).TestCase
TestElection16.settings = settings(TestElection16.settings, max_examples=8, stateful_step_count=60)

TestRingSize16 = model_machine(
    lambda: ringsize_system(16, 4, startup=LATE),
    _ringsize_props(16),
    completion=3000,
    name="RingSize16",
).TestCase
TestRingSize16.settings = settings(TestRingSize16.settings, max_examples=8, stateful_step_count=60)


@pytest.mark.parametrize("n", [7, 10, 13, 16])
def test_random_schedules_elect_exactly_one_leader_on_rings_up_to_16(n: int) -> None:
    result = simulate(
        election_system(n, startup=LATE), _election_props(), runs=6, steps=8 * n * n, seed=n
    )
    assert result.ok and not result.unmet


@pytest.mark.parametrize("n", [7, 10, 13, 16])
def test_random_schedules_keep_ring_size_invariants_on_rings_up_to_16(n: int) -> None:
    result = simulate(
        ringsize_system(n, 3, startup=LATE), _ringsize_props(n), runs=6, steps=6 * n * n, seed=n
    )
    assert result.ok and not result.unmet
