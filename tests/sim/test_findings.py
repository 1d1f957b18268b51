"""What the reactive gait does in physics, and what limits it (docs/findings.md, Simulation)."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import pytest

from kinematics.gravity import next_gravity_angle, next_gravity_angle_as_printed, wrap_degrees
from kinematics.polygon import interior_angle
from sim.model import ModuleParams, build_loop
from sim.scenarios.roll import RollConfig, RollOutputs, run
from sim.world import World

pytestmark = pytest.mark.sim


def test_the_corner_gait_can_stall_where_the_nearest_window_rolls(tmp_path: Path) -> None:
    table = tmp_path / "stall.csv"
    stalled = run(RollConfig(modules=6, seconds=10.0, theta=106.0), RollOutputs(csv=table))
    assert stalled.distance < 0.1  # it never gets going: two opposite modules squeezed ...
    with table.open() as handle:
        last = list(csv.DictReader(handle))[-1]
    pitch = [float(last[f"m{i}_pitch_target"]) for i in range(6)]
    assert pitch[2] == pitch[5] > max(pitch[0], pitch[1], pitch[3], pitch[4])
    rolling = run(RollConfig(modules=6, seconds=10.0, theta=106.0, gait="nearest"))
    assert rolling.steady_speed > 0.5  # ... where the nearest window rolls on


def test_joints_of_2_newton_metres_cannot_roll_a_loop_of_6_one_kilogram_modules() -> None:
    assert run(RollConfig(modules=6, seconds=6.0, params=ModuleParams(torque=2.0))).distance < 0.2
    assert run(RollConfig(modules=6, seconds=6.0, params=ModuleParams(torque=3.0))).distance > 1.0


def test_stronger_faster_motors_do_not_roll_faster() -> None:
    default = run(RollConfig(modules=6, seconds=10.0))
    strong = run(RollConfig(modules=6, seconds=10.0, params=ModuleParams(torque=12.0, speed=10.0)))
    assert not strong.upright  # knocked over by its own squeezes
    weaker = run(RollConfig(modules=6, seconds=10.0, params=ModuleParams(torque=4.0)))
    assert weaker.upright and weaker.steady_speed > 1.1 * default.steady_speed


def test_accelerometers_in_a_standing_loop_follow_eq_4_corrected_not_as_printed() -> None:
    with World() as world:
        loop = build_loop(world, 6)
        sensors = [m.sensor() for m in loop.modules]
        world.step(240)
        for s in sensors:
            s.read()
        world.step(12)
        betas = [math.degrees(math.atan2(r[2], r[0])) for r in (s.read() for s in sensors)]
        alphas = [interior_angle(m.joint_angles()) for m in loop.modules]
    for k in range(5):
        corrected = next_gravity_angle(betas[k], alphas[k])
        printed = next_gravity_angle_as_printed(betas[k], alphas[k])
        assert abs(wrap_degrees(betas[k + 1] - corrected)) < 1.0
        assert abs(wrap_degrees(betas[k + 1] - printed)) > 50.0  # off by 180 - 2 alpha = -60


def test_the_literal_reading_of_the_index_rule_does_not_roll() -> None:
    # On a docked side with index 0 the left module, a hexagon's squeeze is mirror-symmetric
    # and balances; 10 modules roll a little and stop; 8 roll at under 3/4 of the speed of
    # the leading-module reading.
    assert run(RollConfig(modules=6, seconds=10.0, gait="left-on-side")).distance < 0.01
    ten = run(RollConfig(modules=10, seconds=10.0, gait="left-on-side"))
    assert ten.distance < 1.0 and ten.steady_speed < 0.01
    fits = run(RollConfig(modules=8, seconds=10.0, gait="left-on-side"))
    leading = run(RollConfig(modules=8, seconds=10.0, gait="leading-on-side"))
    assert fits.distance < 0.75 * leading.distance


@pytest.mark.parametrize("modules", [6, 8, 10])
def test_index_0_the_last_module_to_land_rolls_every_loop_from_a_side(modules: int) -> None:
    leading = run(RollConfig(modules=modules, seconds=10.0, gait="leading-on-side"))
    assert leading.steady_speed > 0.35
    assert leading.upright
    assert abs(leading.heading_drift) < 5.0
    assert leading.slip_speed < 0.1 * leading.mean_speed


def test_the_loops_own_accelerations_in_the_readings_cost_speed() -> None:
    raw = run(RollConfig(modules=6, seconds=8.0))
    ideal = run(RollConfig(modules=6, seconds=8.0, inclinometer=True))
    filtered = run(RollConfig(modules=6, seconds=8.0, filter_tau=0.05))
    assert raw.steady_speed > 0.35
    assert ideal.steady_speed > 1.3 * raw.steady_speed
    assert filtered.steady_speed > 1.2 * raw.steady_speed
