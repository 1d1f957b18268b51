"""The planner: Table 3's fold-span-resume for any even loop, every plan checked."""

from __future__ import annotations

import numpy as np
import pytest

from kinematics.closure import LoopModel
from kinematics.plan_checks import check_plan
from kinematics.planner import (
    MAX_MODULES,
    check_plannable,
    keyframes,
    plan,
    tilted,
    u_turn_joints,
    wide_squeeze,
)
from kinematics.recovery_plan import committed_plan, table3_plan
from kinematics.repair import motion_gap
from kinematics.statics import Side
from kinematics.superbot import KinematicsError
from tests.kinematics.rebuilt import same_table

SIZES = range(6, MAX_MODULES + 1, 2)


@pytest.mark.parametrize("n", SIZES)
def test_every_keyframe_closes_for_every_even_loop_up_to_16(n: int) -> None:
    model = LoopModel.of(n)
    assert all(model.is_closed(pose) for _, pose in keyframes(n))
    assert model.is_closed(tilted(n, 20))


@pytest.mark.parametrize("n", SIZES)
def test_the_exactly_closed_motions_stay_closed(n: int) -> None:
    """Planar and centrally symmetric, or rigid turns about a common line: no opening at all."""
    model, frames = LoopModel.of(n), dict(keyframes(n))
    for a, b in [("twist", "fold"), ("fold", "block"), ("block", "span"), ("span", "unwind")]:
        assert motion_gap(model, frames[a], frames[b])[0] < 1e-9
    if (n // 2) % 2 == 0:
        squeeze, twist = wide_squeeze(n)
        assert motion_gap(model, frames["polygon"], squeeze)[0] < 1e-9
        assert motion_gap(model, squeeze, twist)[0] < 1e-9


def test_for_six_modules_the_tilted_twist_is_table_3s_step_2_and_the_block_its_step_4() -> None:
    assert np.array_equal(tilted(6, 20), table3_plan().pose(1))
    assert np.array_equal(dict(keyframes(6))["block"], table3_plan().pose(3))
    assert u_turn_joints(6) == ([(1, 2), (2, 0)], (1, 2))


@pytest.mark.slow
def test_the_six_module_plan_passes_every_check_and_is_the_committed_one() -> None:
    planned = plan(6)
    assert planned.report.passed
    assert same_table(planned.plan.table, committed_plan("planned-6-left").table) == []
    assert planned.design.route == "tilted twist" and planned.design.tilt == 20


@pytest.mark.parametrize("n", [8, 10, 12])
def test_the_committed_plans_for_8_to_12_fail_only_the_torque_check(n: int) -> None:
    recovery = committed_plan(f"planned-{n}-left")
    checks = recovery.checks["checks"]
    assert [k for k, c in checks.items() if not c["passed"]] == ["5"]


@pytest.mark.slow
def test_the_eight_module_plan_from_the_wrong_side_does_not_stand_up() -> None:
    report = check_plan(committed_plan("planned-8-left"), side=Side.RIGHT)
    assert not report.check(6).passed


@pytest.mark.parametrize(
    ("n", "message"),
    [(7, "even number"), (4, "at least 6"), (18, "too many to plan"), (True, "integer")],
)
def test_sizes_the_planner_cannot_take_are_refused_in_one_line(n: int, message: str) -> None:
    with pytest.raises(KinematicsError, match=message):
        check_plannable(n)
    with pytest.raises(KinematicsError, match="two joints"):
        wide_squeeze(10)


@pytest.mark.parametrize(
    ("n", "steps", "torque", "route"),
    [
        (6, 28, 4.37, "tilted twist"),
        (8, 17, 7.41, "wide squeeze"),
        (10, 32, 11.02, "tilted twist"),
        (12, 21, 15.60, "wide squeeze"),
    ],
)
def test_the_committed_plans_steps_and_worst_torques(
    n: int, steps: int, torque: float, route: str
) -> None:
    """Re-derived by ``test_plan_files.py`` (6 in CI, 8-12 under ``make test-long``)."""
    recovery = committed_plan(f"planned-{n}-left")
    assert recovery.steps == steps and recovery.checks["design"]["route"] == route
    assert recovery.checks["worst_torque_Nm"] == pytest.approx(torque, abs=0.005)
    assert recovery.checks["checks"]["1"]["worst"] < 1e-9  # every step closed, in k
    assert recovery.checks["checks"]["3"]["worst"] < 0.01  # motions open below 0.01 k
