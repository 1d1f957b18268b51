"""The bridge: one automaton per simulated module, messages only across docked connectors."""

from __future__ import annotations

import math
from fractions import Fraction

import pytest

from protocol.automaton import Automaton, Event, Note, Outcome, Outcomes, Tick, stay
from protocol.topology import End, Port
from sim.bridge import Bridge, TokenRelay
from sim.connectors import Face, Wiring, dock, quat_from_axis_angle
from sim.world import World

pytestmark = pytest.mark.sim

HALF = 0.0762


def _ring(n: int) -> dict[End, End]:
    ring = {End(m, Port.BACK): End((m + 1) % n, Port.FRONT) for m in range(n)}
    return ring | {v: k for k, v in ring.items()}


def _hops(bridge: Bridge[int | None]) -> list[tuple[float, int, object]]:
    return [(round(t, 3), m, note.data) for t, m, note in bridge.notes]


def test_a_token_sent_out_of_back_arrives_at_the_next_front_after_the_latency() -> None:
    bridge = Bridge(TokenRelay(), 4, neighbour=_ring(4).get, latency=0.03)
    bridge.start(0.0)
    bridge.command(2, "inject", 0.0)
    for step in range(1, 13):
        bridge.control_step(step * 0.01)
    assert _hops(bridge) == [(0.03, 3, 1), (0.06, 0, 2), (0.09, 1, 3), (0.12, 2, 4)]
    assert (bridge.sent, bridge.delivered, bridge.lost) == (5, 4, 0)


def _bar(world: World, count: int) -> Wiring:
    east = quat_from_axis_angle((0, 1, 0), math.pi / 2)
    west = quat_from_axis_angle((0, 1, 0), -math.pi / 2)
    boxes = [
        world.add_box(half_extents=(HALF,) * 3, mass=0.5, position=(2 * HALF * i, 0, HALF))
        for i in range(count)
    ]
    wiring = Wiring()
    for i in range(count - 1):
        a = Face(boxes[i], -1, (HALF, 0, 0), east)
        b = Face(boxes[i + 1], -1, (-HALF, 0, 0), west)
        wiring.add(End(i, Port.BACK), End(i + 1, Port.FRONT), dock(world, a, b))
    return wiring


def test_messages_cross_docked_connectors_and_are_lost_once_undocked() -> None:
    with World() as world:
        wiring = _bar(world, 3)
        bridge = Bridge(TokenRelay(), 3, neighbour=wiring.neighbour, latency=0.02)
        bridge.start(0.0)
        bridge.command(0, "inject", 0.0)
        world.step(5)
        bridge.control_step(0.02)
        assert _hops(bridge) == [(0.02, 1, 1)]
        connector = wiring.connector(End(1, Port.BACK))
        assert connector is not None
        connector.undock()  # the hop 1 -> 2 is in flight
        bridge.control_step(0.04)
        assert _hops(bridge) == [(0.02, 1, 1)]
        assert bridge.lost == 1
        assert wiring.neighbour(End(2, Port.FRONT)) is None
        assert wiring.neighbour(End(0, Port.BACK)) == End(1, Port.FRONT)


class _Coin(Automaton[int]):
    name = "coin"

    def initial(self) -> int:
        return 0

    def step(self, state: int, event: Event) -> Outcomes[int]:
        if isinstance(event, Tick):
            return (
                Outcome(Fraction(1, 3), state + 1, (Note("heads"),)),
                Outcome(Fraction(2, 3), state, ()),
            )
        return stay(state)


def test_weighted_outcomes_are_sampled_reproducibly_from_the_seed() -> None:
    def heads(seed: int) -> list[int]:
        bridge = Bridge(_Coin(), 3, neighbour=lambda end: None, seed=seed)
        for step in range(300):
            bridge.control_step(step * 0.01)
        return bridge.states

    assert heads(1) == heads(1)
    assert heads(1) != heads(2)
    assert all(60 < h < 140 for h in heads(1))  # about a third of 300


class _Keeper(Automaton[int]):
    """Counts ticks; a power loss keeps at most 1 of the count (its non-volatile part)."""

    name = "keeper"

    def initial(self) -> int:
        return 0

    def reboot(self, state: int) -> int:
        return min(state, 1)

    def step(self, state: int, event: Event) -> Outcomes[int]:
        return stay(state + 1 if isinstance(event, Tick) else state)


def test_a_reboot_in_the_bridge_keeps_what_the_checker_s_reboot_keeps() -> None:
    # Both take `Automaton.reboot` then `Start`: after three ticks the count is 3, a reboot
    # leaves 1 in each (feeding `Start` to the live state, as the bridge did, left 3).
    from protocol.system import System
    from protocol.topology import Topology

    bridge = Bridge(_Keeper(), 1, neighbour=lambda end: None)
    bridge.start(0.0)
    for k in range(3):
        bridge.control_step(0.1 * k)
    assert bridge.states == [3]
    bridge.restart(0, 0.5)
    system = System(Topology(1, ()), _Keeper())
    vec = system.decode(system.initial()[0][1])
    vec[0] = system.steps.states.id(3)
    ((_, rebooted),) = system.start_afresh(Fraction(1), vec, 0)
    assert rebooted is not None
    assert bridge.states == [1] == [system.steps.states.values[rebooted[0]]]
