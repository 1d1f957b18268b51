"""The module program's host: who drives the joints, recovery ramps, settle derived, the bridge."""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import Any

import pytest

from protocol.automaton import Actuate, Note
from protocol.controller import ControllerConfig, layer_state, mode_of, program
from protocol.modes import Mode, ModesState
from protocol.orientation import Orientation, Side
from protocol.plan import Plan
from protocol.recovery import RecoveryState
from protocol.topology import End, Port
from sim.bridge import Bridge
from sim.host import ProgramHost, Ramp, largest_change, ramp_duration
from sim.scenarios.config import ScenarioError
from sim.scenarios.program import program_setup, settle_ticks

pytestmark = pytest.mark.sim


def _ring(n: int) -> dict[End, End]:
    ring = {End(m, Port.BACK): End((m + 1) % n, Port.FRONT) for m in range(n)}
    return ring | {v: k for k, v in ring.items()}


def test_a_ramp_moves_every_joint_along_the_line_and_all_arrive_together() -> None:
    ramp = Ramp((30.0, 90.0, 30.0), (90.0, 0.0, 20.0), t0=2.0, duration=0.5)
    assert ramp.at(1.0) == (30.0, 90.0, 30.0)
    assert ramp.at(2.25) == pytest.approx((60.0, 45.0, 25.0))
    assert ramp.at(2.5) == ramp.at(9.0) == (90.0, 0.0, 20.0)
    assert not ramp.done(2.49) and ramp.done(2.5)


def test_settle_covers_the_ramp_of_the_last_module_to_hear_a_step() -> None:
    # docs/findings.md (Simulation): ramps at half of 5 rad/s; settle = R - D + 1.
    for table, change, ramp, settle, step in (
        ("repaired", 90.0, 19, 19, 25),
        ("printed", 180.0, 38, 38, 44),
        ("planned", 90.0, 19, 19, 25),
    ):
        setup = program_setup(6, table)
        assert setup.largest_change == change
        assert (setup.ramp_ticks, setup.config.settle, setup.step_ticks) == (ramp, settle, step)
        assert setup.duration == pytest.approx(math.radians(change) / 2.5)
        n, d = 6, setup.mapping.deadline
        # the leader hears the return at N D, the last module ends its ramp at (N - 1) D + R
        assert n * d + setup.config.settle >= (n - 1) * d + setup.ramp_ticks + 1
    assert settle_ticks(19, 1) == 19 and settle_ticks(1, 3) == 0
    assert program_setup(6, "repaired").recovery_seconds == pytest.approx(37.5)


def test_the_ramp_is_the_largest_change_of_any_plan_at_the_share_of_the_joint_speed() -> None:
    toy = Plan.toy(modules=3, steps=3)  # cell (step, 90, hop): pitch 0 -> 1 -> 2
    assert largest_change(toy) == 1.0
    assert ramp_duration([toy], math.radians(4.0), share=0.5) == pytest.approx(0.5)
    with pytest.raises(ValueError, match="share"):
        ramp_duration([toy], 1.0, share=0.0)


def test_the_plans_need_the_torque_the_kinematics_found_and_bad_setups_are_refused() -> None:
    assert program_setup(6).torque == 6.0
    assert program_setup(8).torque == 8.2  # 7.41 N m worst holding torque x 1.1
    assert program_setup(10).torque == 12.2  # 11.02 N m x 1.1
    with pytest.raises(ScenarioError, match="hormone_period"):
        program_setup(6, hormone_period=2)
    with pytest.raises(ScenarioError, match="needs --modules 6"):
        program_setup(8, "printed")
    with pytest.raises(ScenarioError, match="--leader"):
        program_setup(6, leader=6)


def _state(stack: Any, mode: Mode, step: int = -1) -> tuple[Any, ...]:
    names = [layer.name for layer in stack.layers]
    state = list(stack.initial())
    state[names.index("modes")] = ModesState(mode=mode, in_loop=True, size=3)
    state[names.index("recovery")] = RecoveryState(step=step)
    return tuple(state)


def test_the_mode_decides_who_drives_gait_in_roll_ramps_in_recovery_a_hold_otherwise() -> None:
    stack = program(ControllerConfig(modules=3, delay=1))
    gait_angles = (10.0, 90.0, 10.0)
    host = ProgramHost(
        stack, [(60.0, 90.0, 60.0)] * 3, gait=lambda reading: gait_angles, duration=1.0
    )
    bridge = SimpleNamespace(
        states=[
            _state(stack, Mode.ROLL),
            _state(stack, Mode.RECOVERY, 0),
            _state(stack, Mode.IDLE),
        ],
        actuations=[0, 1, 0],
        joints=[None, (0.0, 90.0, 60.0), None],
        notes=[],
    )
    vectors = [(0.0, 0.0, -9.81)] * 3
    assert mode_of(stack, bridge.states[1]) is Mode.RECOVERY
    first = host.control(0.0, bridge, vectors)  # type: ignore[arg-type]
    assert first[0] == gait_angles  # ROLL: the gait
    assert first[1] == (60.0, 90.0, 60.0)  # RECOVERY: a ramp starting where the joints are
    assert first[2] == (60.0, 90.0, 60.0)  # IDLE: holds
    half = host.control(0.5, bridge, vectors)  # type: ignore[arg-type]
    assert half[1] == pytest.approx((30.0, 90.0, 60.0))
    assert host.control(1.0, bridge, vectors)[1] == (0.0, 90.0, 60.0)  # type: ignore[arg-type]
    assert [(m, n) for _, m, n in bridge.notes] == [(1, Note("step", 0))]
    assert host.overlaps == 0
    bridge.actuations[1] += 1  # the next step, after the ramp arrived
    bridge.joints[1] = (0.0, 90.0, 0.0)
    host.control(1.1, bridge, vectors)  # type: ignore[arg-type]
    bridge.actuations[1] += 1  # one more before that ramp arrived: settle too short
    host.control(1.2, bridge, vectors)  # type: ignore[arg-type]
    assert host.overlaps == 1


def test_a_memoised_bridge_runs_the_program_exactly_as_without() -> None:
    stack = program(ControllerConfig(modules=4, delay=1, plans=Plan.toy(modules=4, steps=3)))

    def run(memo: int) -> tuple[list[Any], list[Any]]:
        bridge = Bridge(stack, 4, neighbour=_ring(4).get, latency=0.01, seed=3, memo=memo)
        bridge.start(0.0)
        for tick in range(1, 120):
            bridge.control_step(tick / 30, [Orientation.FALLEN_LEFT] * 4)
        return bridge.states, [(e.time, e.fate, e.msg) for e in bridge.messages]

    assert run(0) == run(10_000)
    assert run(0) == run(50)  # a small cache evicts and still agrees


def _falls_twice(stack: Any, n: int) -> int:
    """Ticks of a flat loop standing up, standing, falling again; the highest step reached in
    the second recovery."""
    bridge = Bridge(stack, n, neighbour=_ring(n).get, latency=0.01)
    bridge.start(0.0)
    tick = 0

    def feed(ticks: int, reading: Orientation) -> None:
        nonlocal tick
        for _ in range(ticks):
            tick += 1
            bridge.control_step(tick / 30, [reading] * n)

    feed(80, Orientation.FALLEN_LEFT)  # recovered: every module ends it on Done
    feed(30, Orientation.UPRIGHT)
    assert {mode_of(stack, s) for s in bridge.states} == {Mode.ROLL}
    feed(1, Orientation.FALLEN_LEFT)
    best = -1
    for _ in range(150):
        feed(1, Orientation.FALLEN_LEFT)
        best = max(best, *(layer_state(stack, s, "recovery").step for s in bridge.states))
    return best


def test_a_loop_that_falls_again_is_recovered_again() -> None:
    n = 4
    stack = program(ControllerConfig(modules=n, delay=1, plans=Plan.toy(modules=n, steps=3)))
    assert _falls_twice(stack, n) == 2


def test_actuate_effects_are_counted_so_a_repeated_step_is_seen() -> None:
    class Twice:
        name = "twice"

        def initial(self) -> int:
            return 0

        def step(self, state: int, event: Any) -> Any:
            from protocol.automaton import stay

            return stay(state, Actuate((0.0, 90.0, 0.0)))

    bridge = Bridge(Twice(), 1, neighbour=lambda end: None)  # type: ignore[arg-type]
    bridge.start(0.0)
    bridge.control_step(0.1)
    assert bridge.actuations == [2] and bridge.joints == [(0.0, 90.0, 0.0)]
    assert Side.LEFT.other is Side.RIGHT
