"""Success rates of the recovery over sides, leaders and seeds (``make test-long``: minutes)."""

from __future__ import annotations

import pytest

from sim.scenarios.complete import CompleteConfig
from sim.scenarios.complete import run as complete
from sim.scenarios.sweep import recover_sweep, summarise

pytestmark = [pytest.mark.sim, pytest.mark.long]


@pytest.mark.parametrize("table", ["repaired", "printed"])
@pytest.mark.parametrize("side", ["left", "right"])
def test_every_module_as_leader_and_every_elected_leader_stands_a_six_module_loop_up(
    table: str, side: str
) -> None:
    # docs/findings.md: 12/12 per side and table with the oracle leader, 4/4 elected.
    rows = recover_sweep(6, table, sides=(side,), leaders="all", seeds=(0, 1), processes=1)
    rows += recover_sweep(6, table, sides=(side,), leaders="elected", seeds=(0, 1, 2, 3))
    for group in summarise(rows):
        assert group["successes"] == group["runs"], group
    stands = [r["time_to_stand"] for r in rows]
    window = (37.0, 38.5) if table == "repaired" else (14.0, 15.5)
    assert all(window[0] <= t <= window[1] for t in stands)
    assert all(r["overlaps"] == 0 for r in rows)


@pytest.mark.parametrize("side", ["left", "right"])
def test_ten_modules_stand_up_with_the_torque_their_plan_needs_not_with_six(side: str) -> None:
    rows = recover_sweep(10, None, sides=(side,), leaders="all", processes=1)
    assert all(r["torque"] == 12.2 for r in rows)
    assert sum(r["success"] for r in rows) == len(rows)
    assert all(32.5 <= r["time_to_stand"] <= 34.0 for r in rows)
    weak = recover_sweep(10, None, sides=(side,), leaders="elected", torque=6.0, processes=1)
    assert not any(r["success"] for r in weak)
    assert all(r["final_tilt"] > 80.0 and r["tracking_error"] > 60.0 for r in weak)


@pytest.mark.parametrize("torque", [None, 12.0, 6.0])
def test_eight_modules_stand_on_end_and_topple_out_of_their_plane_whatever_the_torque(
    torque: float | None,
) -> None:
    rows = recover_sweep(8, None, sides=("left",), leaders="elected", torque=torque)
    assert not any(r["success"] for r in rows)
    assert all(r["final_tilt"] > 80.0 for r in rows)  # back on its side


def test_without_the_debounce_the_leader_of_a_pushed_loop_runs_the_other_side_s_table() -> None:
    result = complete(CompleteConfig(fallen_hold=0.0))
    assert not result.success and result.failed_phase == "recover"
