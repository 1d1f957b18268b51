"""Ring size first (with the quiet period), then the election on the learned size.

The election is the FIFO variant (the links are FIFO); each module is a `Stack` of the two
automata, and the election starts when the ring-size layer publishes its decision.
"""

from __future__ import annotations

from fractions import Fraction

import pytest

from protocol.checker import Bounds, Symmetry, check, explore
from specs.ringsize import composed_error, composed_properties, composed_system


def test_two_modules_always_end_with_one_leader() -> None:
    assert composed_error(2, 2, quiet=1, deadline=1) == (0, 0, 683)


def test_a_wrong_size_propagates_three_modules_fail_as_often_as_their_size_is_wrong() -> None:
    # Instantaneous delivery (D = 0) is safe with Q = 1: the composed error is the size error.
    low, high, states = composed_error(3, 2, quiet=1, deadline=0)
    assert low == high == Fraction(1, 4) and states == 2424


def test_with_delays_and_the_safe_quiet_period_the_error_is_still_the_size_error() -> None:
    low, high, states = composed_error(3, 2, quiet=4, deadline=1)
    assert low == pytest.approx(0.25, abs=1e-12) and high == pytest.approx(0.25, abs=1e-12)
    assert states == 12560


def test_the_composition_is_safe_and_elects_on_the_learned_size() -> None:
    result = check(
        composed_system(3, 2, quiet=4, deadline=1), composed_properties(3), symmetry=True
    )
    assert all(d.ok for d in result.discoveries.values())
    assert result.discoveries["a leader is elected on the learned size"].trace is not None


def test_with_a_wrong_size_the_election_livelocks_with_a_message_circling_for_ever() -> None:
    # All three drew the same size id: everyone decides 2 on a ring of 3; a message reaches
    # hop 2 at the wrong module and circles (its hop count is clamped at N + 1).
    system = composed_system(3, 2, quiet=1, deadline=0)
    exp = explore(system, symmetry=Symmetry(system))
    circling = [
        k
        for k in exp.graph.keys
        if any(getattr(m.msg, "hop_count", 0) == 4 for _, _, m in system.view(k).in_flight())
    ]
    assert circling


def test_too_short_a_quiet_period_lets_sizes_disagree_and_messages_pile_up() -> None:
    system = composed_system(3, 2, quiet=1, deadline=1)
    result = check(system, composed_properties(3), symmetry=True, bounds=Bounds(max_states=20_000))
    found = result.discoveries["a decided size is final"]
    assert found.status == "violated" and found.trace is not None and len(found.trace) == 4
    assert not result.complete  # modules on different sizes keep redrawing: no end
