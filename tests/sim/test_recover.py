"""The module program stands a flat loop up: both sides, the printed and the repaired table."""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path

import pytest

from sim.cli import main
from sim.scenarios.recover import RecoverConfig, RecoverResult, run

pytestmark = pytest.mark.sim

SEQUENCE_REPAIRED = 37.5
"""docs/findings.md: the repaired table's 45 steps take 37.5 s on the program's schedule ..."""
STAND_WINDOW = (36.5, 39.5)
"""... and the loop stands 37-39 s after power-up (detection, size and election take 1.3-1.5 s,
the last step's ramp ends before the Done announcement returns)."""
CLOSURE = 0.001
"""docs/findings.md: docked faces stay within 1 mm of each other throughout a recovery."""
LAG_REPAIRED = 30.0
"""docs/findings.md: no joint lags its ramp by more than 30 degrees on the repaired table ..."""
LAG_PRINTED = 90.0
"""... while the printed table's steps 5-8 leave joints more than 90 degrees from target."""


@pytest.fixture(scope="module")
def repaired_left(tmp_path_factory: pytest.TempPathFactory) -> tuple[int, dict[str, object], Path]:
    out = tmp_path_factory.mktemp("recover")
    plot = out / "recover.png"
    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        code = main(["sim", "recover", "--format", "json", "--plot", str(plot)])
    return code, json.loads(buffer.getvalue()), plot


def test_the_program_stands_a_loop_flat_on_its_left_up_and_it_rolls_away(
    repaired_left: tuple[int, dict[str, object], Path],
) -> None:
    code, result, plot = repaired_left
    assert code == 0 and result["success"] is True
    assert result["elected"] is True and result["leader"] is not None
    assert result["sequence_seconds"] == SEQUENCE_REPAIRED
    stood = result["time_to_stand"]
    rolled = result["time_to_roll"]
    assert isinstance(stood, float) and isinstance(rolled, float)
    assert STAND_WINDOW[0] <= stood <= STAND_WINDOW[1]
    assert rolled - stood < 2.0
    assert result["overlaps"] == 0 and result["mismatches"] == 0
    assert result["closure_error_max"] < CLOSURE  # type: ignore[operator]
    assert result["tracking_error"] < LAG_REPAIRED  # type: ignore[operator]
    assert set(result["final_modes"]) == {"ROLL"}  # type: ignore[arg-type]
    assert result["config"] == RecoverConfig().to_mapping()  # the run that produced it
    assert plot.stat().st_size > 0


@pytest.fixture(scope="module")
def repaired_right() -> RecoverResult:
    return run(RecoverConfig(side="right", leader=4, seed=1))


def test_from_the_right_with_any_module_told_it_leads_it_stands_up_too(
    repaired_right: RecoverResult,
) -> None:
    r = repaired_right
    assert r.success and not r.elected and r.leader == 4
    assert r.time_to_stand is not None
    assert STAND_WINDOW[0] <= r.time_to_stand <= STAND_WINDOW[1]
    assert r.overlaps == 0 and r.closure_error_max < CLOSURE
    assert r.tracking_error < LAG_REPAIRED


@pytest.mark.parametrize(("side", "leader"), [("left", None), ("right", 2)])
def test_the_printed_table_with_its_mirror_stands_the_loop_though_its_joints_miss_steps_5_to_8(
    side: str, leader: int | None
) -> None:
    r = run(RecoverConfig(table="printed", side=side, leader=leader))  # type: ignore[arg-type]
    assert r.success and r.steps == 9
    assert r.time_to_stand is not None and r.time_to_stand < 16.0
    assert r.tracking_error > LAG_PRINTED  # the loop cannot take the open poses


def test_the_paper_s_one_table_leaves_a_loop_fallen_on_its_right_flat() -> None:
    r = run(RecoverConfig(table="printed", side="right", one_table=True, seconds=16.0))
    assert r.one_table and not r.success
    assert r.time_to_stand is None
    assert r.terminated is not None  # the sequence ran to its end ...
    assert r.final_tilt > 80.0  # ... and the loop still lies flat


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["recover", "--modules", "7"], "--modules must be even and at least 6, got 7"),
        (["recover", "--table", "printed", "-n", "8"], "Table 3 is for 6 modules"),
        (["recover", "--leader", "6"], "--leader must be a module 0..5, got 6"),
        (["recover", "--torque", "0"], "--torque must be positive"),
        (["recover", "--seconds", "-1"], "--seconds must be positive"),
        (["complete", "-n", "18"], "more than the planner plans"),
        (["faults", "loss", "--loss", "1.5"], "--loss must be a probability"),
        (["faults", "break", "--break-force", "0"], "--break-force must be positive"),
        (["recover", "--program", "timeout=5"], "timeout 5 is below 13"),  # ControllerError
        (["complete", "--program", "quiet=2"], "quiet 2 is below 7"),
        (["recover", "--program", "nope=3"], "no setting 'nope'"),
        (["faults", "restart", "--program", "timeout"], "FIELD=VALUE"),
    ],
)
def test_bad_input_to_the_program_scenarios_is_one_line_and_exit_2(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["sim", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
