"""Faults during a recovery, set beside what the checker says: breaks, reboots, lost messages."""

from __future__ import annotations

import pytest

from protocol.controller import layer_state
from protocol.orientation import Orientation
from protocol.topology import End, Port
from sim.bridge import Bridge
from sim.scenarios.config import ScenarioError
from sim.scenarios.faults import BREAK_FORCE, FaultsConfig, run
from sim.scenarios.program import program_setup

pytestmark = pytest.mark.sim

IDLE_BOUND = 20 * (1 / 30)
"""protocol.bounds.stabilisation_bound(6, 1, 8, 13) = 20 ticks: every module IDLE within it."""


def test_a_connector_that_breaks_in_the_fold_up_opens_the_loop_and_every_module_idles() -> None:
    result = run(FaultsConfig(fault="break"))
    assert result.as_claimed, result.render()
    assert result.fired is not None and result.recover.connectors_broken >= 1
    assert result.bound == pytest.approx(IDLE_BOUND)
    assert result.idle_after is not None and result.idle_after <= IDLE_BOUND
    assert set(result.recover.final_modes) == {"IDLE"} and not result.recover.success
    assert BREAK_FORCE == 600.0


def test_lost_recovery_messages_are_retransmitted_and_the_loop_still_stands() -> None:
    result = run(FaultsConfig(fault="loss-recovery", table="printed"))
    assert result.as_claimed, result.render()
    assert result.recover.messages_lost > 0 and result.retransmissions > 0
    assert result.recover.success


def test_a_rebooted_module_sizes_the_ring_alone_and_its_size_check_stops_the_recovery() -> None:
    # No physics: the program on a ring of six lying flat, module 3 rebooting mid-sequence.
    setup = program_setup(6, "repaired")
    stack, n = setup.stack, 6
    ring = {End(m, Port.BACK): End((m + 1) % n, Port.FRONT) for m in range(n)}
    ring |= {v: k for k, v in ring.items()}
    bridge = Bridge(stack, n, neighbour=ring.get, latency=0.01, memo=50_000)
    bridge.start(0.0)
    for tick in range(1, 700):
        bridge.control_step(tick / 30, [Orientation.FALLEN_LEFT] * n)
        if tick == 300:
            bridge.restart(3, tick / 30)
    after = [(m, note.kind, note.data) for t, m, note in bridge.notes if t > 10.0]
    assert (3, "size", 2) in after and (3, "size-mismatch", 2) in after
    assert not any(kind == "recovery-terminated" for _, kind, _ in after)
    steps = [layer_state(stack, s, "recovery").step for s in bridge.states]
    assert max(steps) < setup.steps - 1  # stuck half way


def test_a_module_rebooted_in_the_fold_up_sizes_a_ring_of_2_rolls_and_stalls_the_rest() -> None:
    result = run(FaultsConfig(fault="restart", seconds=20.0))
    assert result.module is not None
    learnt = [(kind, value) for _, kind, value in result.rebooted]
    assert ("size", "2") in learnt  # nobody else reruns ring size: it counts itself twice
    assert ("mode", "ROLL") in learnt  # the half-folded loop does not lie flat around it
    assert result.recover.final_modes[result.module] == "ROLL"
    assert result.recover.terminated is None and not result.recover.success
    assert not result.as_claimed  # the checker, with the size given, says it terminates


def test_bad_faults_are_refused() -> None:
    with pytest.raises(ScenarioError, match="fault takes break, restart"):
        FaultsConfig(fault="meteor")
    with pytest.raises(ScenarioError, match="fault needs a value"):
        FaultsConfig()


def test_losing_messages_of_every_layer_keeps_opening_the_loop_for_loop_detection() -> None:
    # AC's window is P + D = 2 ticks: two lost probes in a row and a docked face reads
    # missing; with 12 docked ends at 5% loss that is about once a second.
    result = run(FaultsConfig(fault="loss", seconds=10.0))
    assert result.recover.messages_lost > 0
    assert result.recover.idle_relapses >= 5
    assert not result.recover.success and not result.as_claimed
