"""Success rates of the recovery over sides, leaders and seeds (``make test-long``: minutes).

Each test runs its grid as a sweep of the ``recover`` study (`sweep.studies`, the code the
committed `sweeps/recover_*.toml` results come from) one cell after another in this process,
and asserts what docs/findings.md (Simulation) claims of those runs. The committed results
are checked against the findings without pybullet by `tests/sweep/test_findings_tables.py`.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import pytest

from sim.scenarios.complete import CompleteConfig
from sim.scenarios.complete import run as complete
from sweep.runner import run_sweep
from sweep.store import read_rows
from sweep.sweepfile import parse

pytestmark = [pytest.mark.sim, pytest.mark.long]


def recover(out: Path, seeds: str, **grid: Any) -> list[dict[str, Any]]:
    """The rows of a ``recover`` sweep over ``grid`` (TOML values), run serially into ``out``."""
    lines = [f"{name} = {value}" for name, value in grid.items()]
    text = f'study = "recover"\nseeds = {seeds}\n[grid]\n' + "\n".join(lines) + "\n"
    sweep = parse(text, name="test")
    summary = run_sweep(sweep, out, workers=0, stream=io.StringIO())
    assert summary.failed == 0 and summary.ok == summary.cells, summary
    return read_rows(out)


@pytest.mark.parametrize("table", ["repaired", "printed"])
@pytest.mark.parametrize("side", ["left", "right"])
def test_every_module_as_leader_and_every_elected_leader_stands_a_six_module_loop_up(
    table: str, side: str, tmp_path: Path
) -> None:
    # docs/findings.md: 12/12 per side and table with the oracle leader, 4/4 elected.
    grid = {"modules": 6, "table": f'"{table}"', "side": f'"{side}"'}
    told = recover(tmp_path / "told", "[0, 1]", **grid, leader='"all"')
    elected = recover(tmp_path / "elected", '"0..3"', **grid, leader='"elected"')
    assert len(told) == 12 and len(elected) == 4
    assert all(r["success"] for r in told + elected)
    assert sorted(r["led_by"] for r in told) == sorted(list(range(6)) * 2)
    assert all(r["elected"] and r["led_by"] is not None for r in elected)
    window = (37.0, 38.5) if table == "repaired" else (14.0, 15.5)
    assert all(window[0] <= r["time_to_stand"] <= window[1] for r in told + elected)
    assert all(r["overlaps"] == 0 for r in told + elected)


@pytest.mark.parametrize("side", ["left", "right"])
def test_ten_modules_stand_up_with_the_torque_their_plan_needs_not_with_six(
    side: str, tmp_path: Path
) -> None:
    grid = {"modules": 10, "table": '"planned"', "side": f'"{side}"'}
    rows = recover(tmp_path / "planned", "[0]", **grid, leader='"all"')
    assert len(rows) == 10 and all(r["used_torque"] == 12.2 for r in rows)
    assert all(r["success"] for r in rows)
    assert all(32.5 <= r["time_to_stand"] <= 34.0 for r in rows)
    weak = recover(tmp_path / "weak", "[0]", **grid, leader='"elected"', torque=6.0)
    assert len(weak) == 1 and not any(r["success"] for r in weak)
    assert all(r["final_tilt"] > 80.0 and r["tracking_error"] > 60.0 for r in weak)


@pytest.mark.parametrize("torque", ['"default"', "12.0", "6.0"])
def test_eight_modules_stand_on_end_and_topple_out_of_their_plane_whatever_the_torque(
    torque: str, tmp_path: Path
) -> None:
    grid = {"modules": 8, "table": '"planned"', "side": '"left"', "torque": torque}
    rows = recover(tmp_path, "[0]", **grid, leader='"elected"')
    assert len(rows) == 1 and not any(r["success"] for r in rows)
    # stood on end, then back on its side before its sequence ended; the program sees the
    # fall and starts over, so the run's bound may end in the next attempt (any final tilt)
    assert all(r["toppled"] is not None and r["toppled"] < r["terminated"] for r in rows)


def test_without_the_debounce_the_leader_of_a_pushed_loop_runs_the_other_side_s_table() -> None:
    result = complete(CompleteConfig(fallen_hold=0.0))
    assert not result.success and result.failed_phase == "recover"
