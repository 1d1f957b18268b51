"""Issue 26, item 5 (physics side): a reboot at a chosen moment and module, success as the
issue states it, and the ``faults`` sweep study.

The refusals run no physics; the reboot moment is checked on runs of a few simulated seconds
through what the bridge recorded (the rebooted module's notes); one lossless run of the whole
recovery checks that a fault run that stands exits 0 and reports its figures.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest

from sim.cli import main
from sim.scenarios.configs import FaultsConfig, ScenarioError
from sweep.errors import SweepError
from sweep.studies import faults_config, get, program_fields
from sweep.sweepfile import load, parse

pytestmark = pytest.mark.sim

ROOT = Path(__file__).resolve().parents[2]
TICK = 1 / 30


def one_line_error(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    code = main(["sim", "faults", *argv])
    err = capsys.readouterr().err
    assert code == 2, err
    lines = [line for line in err.splitlines() if not line.startswith("pybullet build time")]
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (["restart", "--at", "-1"], "--at must be a simulated time of at least 0 s, got -1.0"),
        (["restart", "--at", "nan"], "--at must be a simulated time of at least 0 s, got nan"),
        (["restart", "--at", "5", "--seconds", "4"], "--at 5 s is outside the run, which ends"),
        (["break", "--at", "3"], "--at is for restart and restart-leader, not the fault break"),
        (["loss", "--at", "3"], "--at is for restart and restart-leader, not the fault loss"),
        (["restart", "--victim", "6"], "--victim must be a module 0..5, got 6"),
        (["restart", "--module", "-1"], "--victim must be a module 0..5, got -1"),
        (["restart", "-n", "10", "--module", "10"], "--victim must be a module 0..9, got 10"),
        (["restart-leader", "--module", "2"], "--victim is for restart (restart-leader reboots"),
        # After the stated bound of the fault-free recovery (47.5 s for six): refused when the
        # run starts, before the physics.
        (["restart", "--at", "50"], "--at 50 s is outside the run: a reboot comes within"),
        (["restart-leader", "-n", "10", "--at", "41"], "the recovery, 40.9 s for 10 modules"),
    ],
)
def test_a_bad_reboot_moment_or_module_is_one_line_and_exit_2(
    argv: list[str], says: str, capsys: pytest.CaptureFixture[str]
) -> None:
    line = one_line_error(capsys, argv)
    assert line.startswith("rolltrack: error: ") and says in line, line


def test_module_and_victim_are_one_flag() -> None:
    from sim.cli import build_parser
    from sim.commands.scenario import load_run

    parser, _ = build_parser()
    for flag in ("--module", "--victim"):
        args = parser.parse_args(["sim", "faults", "restart", flag, "4", "--at", "2"])
        config = load_run(FaultsConfig, args, positional=("fault",))
        assert (config.victim, config.at) == (4, 2.0)
    with pytest.raises(ScenarioError, match="at must be a simulated time"):
        FaultsConfig(fault="restart", at=math.inf)


def reboot(
    capsys: pytest.CaptureFixture[str], fault: str, *flags: str, seconds: float = 2.5
) -> dict[str, Any]:
    """A short run of ``fault`` (a few simulated seconds, flat on the floor), as JSON: it
    never stands in that time, so it exits 1."""
    argv = ["sim", "faults", fault, *flags, "--seconds", str(seconds), "--format", "json"]
    assert main(argv) == 1
    out = capsys.readouterr().out
    return dict(json.loads(out))


def test_at_moves_the_reboot_to_the_moment_asked(capsys: pytest.CaptureFixture[str]) -> None:
    # Module 3 reboots at the first control step at or after --at (`fired`). A reboot starts
    # from what the program keeps across a power loss (`Automaton.reboot`: nothing, by
    # default), so no mode changes at that instant; the module's first note comes later.
    for at in (1.8, 2.9):
        data = reboot(capsys, "restart", "--at", str(at), "--module", "3", seconds=3.5)
        assert data["module"] == 3
        assert at <= data["fired"] < at + TICK
        assert all(note[0] >= data["fired"] - 1e-9 for note in data["rebooted"])
        assert not data["success"] and not data["passed"] and not data["stood"]
        assert data["messages_sent"] == data["messages_total"] > 0  # it never stood
        assert sum(data["messages_by_layer"].values()) == data["messages_sent"]


def test_a_reboot_of_the_leader_before_there_is_one_waits_for_it(
    capsys: pytest.CaptureFixture[str],
) -> None:
    # Detection, size and election take 1.3-1.5 s: asked for 0.3 s, the leader's reboot
    # comes once a leader is known, and it is that leader which reboots.
    data = reboot(capsys, "restart-leader", "--at", "0.3")
    assert data["fired"] is not None and 1.0 < data["fired"] < 2.0
    assert data["module"] == data["led_before"] is not None
    data = reboot(capsys, "restart", "--at", "0.3")
    assert data["module"] == (data["led_before"] + 2) % 6


@pytest.mark.slow
def test_a_fault_run_that_stands_and_rolls_exits_0_and_reports_its_recovery(
    capsys: pytest.CaptureFixture[str],
) -> None:
    # Loss 0: the recovery of sim recover (37.5-37.9 s to stand), under the fault's judge.
    assert main(["sim", "faults", "loss", "--loss", "0", "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["passed"] and data["success"] and data["stood"]
    assert 37.0 <= data["stood_at"] <= 38.5 and data["stand_after_fault"] == data["stood_at"]
    assert data["rolled_at"] > data["stood_at"] and data["run_seconds"] == pytest.approx(95.0)
    assert data["relapses"] == data["relapses_after"] == 0
    assert data["led_before"] in data["leaders_after"] and len(data["leaders_after"]) == 1
    layers = data["messages_by_layer"]
    assert {"ac", "recovery"} <= set(layers) and sum(layers.values()) == data["messages_sent"]
    assert 0 < data["messages_sent"] < data["messages_total"]  # it ran on a second after


# -- the sweep study ----------------------------------------------------------------------------
CELL = {
    "modules": 6,
    "table": None,
    "side": "left",
    "fault": "restart",
    "loss": 0.05,
    "at": 9.0,
    "victim": None,
    "leader": None,
    "torque": None,
    "bound": None,
    "program": None,
    "seed": 1,
}


def test_the_faults_study_builds_each_cell_into_a_faults_config() -> None:
    assert faults_config(CELL) == FaultsConfig(fault="restart", at=9.0, seed=1)
    cell = {**CELL, "modules": 10, "victim": 7, "bound": 60.0, "program": "timeout=25"}
    built = faults_config(cell)
    assert (built.modules, built.victim, built.seconds) == (10, 7, 60.0)
    assert built.changes == {"timeout": 25}
    assert program_fields("epochs=true, probe_window=9") == {"epochs": True, "probe_window": 9}
    validate = get("faults").validate
    assert validate is not None and validate(CELL) is None


@pytest.mark.parametrize(
    ("grid", "says"),
    [
        ("at = -1.0", "at must be at least 0, got -1"),
        ("victim = 6", "victim must be a module 0..5, got 6"),
        ('fault = "loss"\nvictim = 2', "victim is for restart"),
        ('fault = "break"\nat = 3.0', "at is for restart and restart-leader"),
        ("at = 50.0", "at 50 s is outside the run: a reboot comes within the stated bound"),
        ("at = 5.0\nbound = 4.0", "at 5 s is outside the run, which ends at 4 s (bound)"),
        ('at = 5.0\nprogram = "probe_window"', "program takes FIELD=VALUE"),
        ('at = 5.0\nprogram = "timeout=3"', "timeout 3 is below 13"),
        ('at = 5.0\nprogram = "no_such_field=1"', "no setting 'no_such_field'"),
        ("at = 5.0\nprogram = 3", "program must be text"),
        ("modules = 7", "modules must be even"),
    ],
)
def test_the_faults_study_refuses_bad_grids_before_any_cell_runs(grid: str, says: str) -> None:
    fault = "" if "fault =" in grid else 'fault = "restart"\n'
    text = f'study = "faults"\nseeds = [0]\n[grid]\nmodules = 6\n{fault}{grid}\n'
    if "modules =" in grid:
        text = text.replace("modules = 6\n", "", 1)
    with pytest.raises(SweepError, match=r"^sweep: ") as err:
        parse(text, name="sweep").cells()
    assert says in str(err.value) and "\n" not in str(err.value), err.value


def test_the_committed_fault_sweeps_cover_the_grid_the_issue_asks_for() -> None:
    loss = [c.config for c in load(ROOT / "sweeps" / "faults_loss.toml").cells()]
    assert {c["loss"] for c in loss} == {0.0, 0.02, 0.05, 0.10, 0.20}
    assert {c["modules"] for c in loss} == {6, 10}
    assert {c["side"] for c in loss} == {"left", "right"}
    assert len({c["seed"] for c in loss}) >= 2 and {c["fault"] for c in loss} == {"loss"}
    reboots = [c.config for c in load(ROOT / "sweeps" / "faults_reboot.toml").cells()]
    assert len({c["at"] for c in reboots}) >= 10 and {c["modules"] for c in reboots} == {6, 10}
    assert {c["fault"] for c in reboots} == {"restart", "restart-leader"}  # leader or not
    for name in ("faults_loss", "faults_reboot"):  # the baselines are cells of the full files
        full = {c.key for c in load(ROOT / "sweeps" / f"{name}.toml").cells()}
        small = {c.key for c in load(ROOT / "sweeps" / f"{name}_baseline.toml").cells()}
        assert small and small <= full, name
