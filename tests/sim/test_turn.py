"""Turning while rolling (section 5): the gait, the connector springs, the scenario, the CLI.

Short runs here; the sweep's cells (``docs/turning/sweep.json``) are re-derived under
``@pytest.mark.long``. The numbers asserted are those of docs/findings.md, *Turning
(simulation)*, at the tolerance stated there.
"""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from kinematics.turning import GAMMA_LIMIT
from sim.compliance import COMPLIANCES, rotation_vectors
from sim.gaits import default_theta
from sim.layout import superbot_layout
from sim.scenarios.configs import BREAK_FORCE, MAX_GAMMA
from sim.scenarios.turn import Outputs, TurnConfig, TurnResult, run
from sim.scenarios.turn_late import late_study, tally
from sim.scenarios.turn_measure import heading_fit
from sim.scenarios.turn_sweep import SECONDS, run_cell
from sim.turning import turning_pose

pytestmark = pytest.mark.sim

SWEEP = Path(__file__).resolve().parents[2] / "docs" / "turning" / "sweep.json"


def _sweep() -> dict[str, Any]:
    data: dict[str, Any] = json.loads(SWEEP.read_text())
    return data


def _row(cell: tuple[int, float, bool, bool, str], seed: int) -> dict[str, Any]:
    n, gamma, cb, weak, connectors = cell
    for r in _sweep()["rows"]:
        key = (r["modules"], r["gamma"], r["counter_balance"], r["weak_motors"], r["connectors"])
        if key == (n, gamma, cb, weak, connectors) and r["seed"] == seed:
            return dict(r)
    raise KeyError((n, gamma, cb, weak, connectors, seed))


def _cell(n: int, gamma: float, cb: bool, connectors: str, weak: bool = False) -> dict[str, Any]:
    for r in _sweep()["summary"]:
        key = (r["modules"], r["gamma"], r["counter_balance"], r["weak_motors"], r["connectors"])
        if key == (n, gamma, cb, weak, connectors):
            return dict(r)
    raise KeyError((n, gamma, cb, weak, connectors))


@pytest.mark.parametrize("n", [6, 8, 10])
def test_the_turning_pose_twists_the_next_two_to_land_and_counter_balances_the_diagonal(
    n: int,
) -> None:
    layout = superbot_layout()
    rolls = [r for _, r, _ in turning_pose(n, default_theta(n), layout, 12.0)]
    expected = [90.0] * n
    expected[1], expected[2] = 78.0, 102.0
    expected[n // 2 + 1], expected[(n // 2 + 2) % n] = 102.0, 78.0
    assert rolls == expected
    alone = [
        r for _, r, _ in turning_pose(n, default_theta(n), layout, 12.0, counter_balance=False)
    ]
    assert alone[n // 2 + 1] == alone[(n // 2 + 2) % n] == 90.0


def test_the_cli_caps_match_the_library() -> None:
    # the command's --gamma and --connectors are generated from these fields
    fields = TurnConfig.fields()
    assert MAX_GAMMA == GAMMA_LIMIT == fields["gamma"][2].high == -(fields["gamma"][2].low or 0)
    assert tuple(COMPLIANCES) == fields["connectors"][2].choices


def test_rotation_vectors_agree_with_scipy() -> None:
    rng = np.random.default_rng(3)
    vectors = rng.normal(size=(20, 3)) * 0.7
    matrices = Rotation.from_rotvec(vectors).as_matrix()
    assert np.allclose(rotation_vectors(matrices), vectors, atol=1e-9)


def test_the_heading_fit_of_a_circle() -> None:
    t = np.arange(0.0, 20.0, 0.05)
    radius, omega = 2.0, math.radians(5.0)
    xy = np.c_[radius * np.sin(omega * t), radius * (1 - np.cos(omega * t))]
    fit = heading_fit(t, np.degrees(omega * t), xy)
    assert fit.deg_per_s == pytest.approx(5.0)
    assert fit.radius == pytest.approx(radius, rel=0.01)


@pytest.mark.parametrize(
    "argv",
    [
        ["--gamma", "91"],
        ["--gamma", "nan"],
        ["--modules", "7"],
        ["--modules", "18"],
        ["--seconds", "0"],
        ["--seconds", "1e9"],
        ["--seed", "-1"],
        ["--counter-balance", "yes"],
        ["--weak-motors", "2"],
        ["--connectors", "springy"],
        ["--record", "/no/such/folder/x.gif"],
    ],
)
def test_bad_input_is_one_line_and_exit_2(argv: list[str]) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "sim.cli", "sim", "turn", *argv],
        capture_output=True,
        text=True,
        check=False,
        timeout=120,
    )
    assert done.returncode == 2, done.stderr
    lines = [line for line in done.stderr.splitlines() if not line.startswith("pybullet build")]
    assert len(lines) == 1, done.stderr
    assert done.stdout == ""


@pytest.fixture(scope="module")
def rigid() -> TurnResult:
    """The sweep's cell: 6 modules, gamma 5, counter-balance on, rigid connectors, seed 0."""
    return run(TurnConfig(modules=6, gamma=5.0, seconds=SECONDS, seed=0))


def test_every_module_switches_to_turn_and_twists_its_roll_joint(rigid: TurnResult) -> None:
    assert rigid.commanded_at is not None and rigid.turning_at is not None
    assert rigid.turning_at - rigid.commanded_at < 1.0
    assert rigid.late_switches == 0  # the fix: no gait switch mid-fall
    assert not rigid.fell


def test_rigid_connectors_let_the_roll_joints_reach_only_part_of_the_twist(
    rigid: TurnResult,
) -> None:
    """findings: with the rigid constraint the twisted roll joints reach 30-50 % of gamma
    (the servos give, the connectors barely: closure error below 1 mm)."""
    assert 0.3 <= rigid.twist_reached <= 0.5
    assert rigid.closure_error_max < 0.001


def test_a_run_reproduces_its_committed_sweep_row(rigid: TurnResult) -> None:
    row = _row((6, 5.0, True, False, "rigid"), 0)
    assert rigid.deg_per_s == pytest.approx(row["deg_per_s"], abs=0.05)
    assert rigid.twist_reached == pytest.approx(row["twist_reached"], abs=0.01)


@pytest.mark.parametrize("gamma", [5.0, -5.0])
def test_the_sign_of_gamma_sets_the_direction_of_the_turn(gamma: float) -> None:
    """findings: over 12 s (rigid, seed 0) gamma +5 turns clockwise seen from above and
    gamma -5 anticlockwise, each at 2 to 15 deg/s."""
    result = run(TurnConfig(modules=6, gamma=gamma, seconds=12.0, seed=0))
    assert not result.fell
    assert 2.0 <= abs(result.deg_per_s) <= 15.0
    assert math.copysign(1.0, result.deg_per_s) == -math.copysign(1.0, gamma)


def test_springs_hold_a_rolling_loop_and_let_the_joints_twist_further() -> None:
    """findings: the soft springs hold a loop that rolls (gamma 0: no fall, faces under 2 cm
    apart); at gamma 5 the joints reach more of the twist than with the rigid constraint."""
    straight = run(TurnConfig(modules=6, gamma=0.0, connectors="soft", seconds=2.0))
    assert not straight.fell and straight.closure_error_max < 0.02
    twisted = run(TurnConfig(modules=6, gamma=5.0, connectors="soft", seconds=1.5))
    assert twisted.twist_reached > 0.7


def test_a_late_command_switches_the_gait_mid_fall_only_without_the_fix() -> None:
    """Section 7.1: the paper's program switches the gait of modules that are tipping when
    TURN arrives; timed to the landing, no module ever switches mid-fall."""
    results = late_study(gamma=5.0, connectors="rigid", phases=(0.0, 0.15))
    counts = tally(results)
    assert counts["paper"]["runs_switched_mid_fall"] >= 1
    assert counts["fixed"]["modules_switched_mid_fall"] == 0


JSON_RUN = ("--gamma", "0", "--seconds", "1", "--format", "json")


def test_the_cli_reports_json_and_exits_0_when_it_stays_up() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "sim.cli", "sim", "turn", *JSON_RUN],
        capture_output=True,
        text=True,
        check=False,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    data = json.loads(done.stdout)
    assert data["fell"] is False and data["commanded_at"] is not None
    assert {"deg_per_s", "deg_per_m", "radius", "load_turn"} <= set(data)
    assert TurnConfig.from_mapping(data["config"]) == TurnConfig(gamma=0.0, seconds=1.0)


# -- the committed sweep (docs/turning/sweep.json): what the findings read off it ----------------
def test_sweep_rigid_without_counter_balance_turns_up_to_gamma_10_and_falls_at_20() -> None:
    """findings: six modules, rigid, no counter-balance: gamma 5 and 10 turn in every run
    (mean -7.6 and -11.7 deg/m, +-0.1), gamma 20 falls in every run."""
    assert _cell(6, 5.0, False, "rigid")["falls"] == 0
    assert _cell(6, 10.0, False, "rigid")["falls"] == 0
    assert _cell(6, 20.0, False, "rigid")["falls"] == 3
    assert _cell(6, 5.0, False, "rigid")["deg_per_m_mean"] == pytest.approx(-7.6, abs=0.1)
    assert _cell(6, 10.0, False, "rigid")["deg_per_m_mean"] == pytest.approx(-11.7, abs=0.1)


def test_sweep_gamma_7_5_turns_fastest_and_falling_starts_at_12_5() -> None:
    """findings: six rigid modules without the counter-balance: no fall up to gamma 10, 2 of 3
    at 12.5 and 15, 3 of 3 at 17.5; gamma 7.5 turns at -21.6 deg/m (+-0.1), every seed
    between -18.7 and -24.2; gamma 2.5 at +0.6 (+-0.1)."""
    falls = {g: _cell(6, g, False, "rigid")["falls"] for g in (2.5, 7.5, 12.5, 15.0, 17.5)}
    assert falls == {2.5: 0, 7.5: 0, 12.5: 2, 15.0: 2, 17.5: 3}
    assert _cell(6, 7.5, False, "rigid")["deg_per_m_mean"] == pytest.approx(-21.6, abs=0.1)
    seeds = [_row((6, 7.5, False, False, "rigid"), s)["deg_per_m"] for s in (0, 1, 2)]
    assert all(-24.2 - 0.05 <= v <= -18.7 + 0.05 for v in seeds)
    assert _cell(6, 2.5, False, "rigid")["deg_per_m_mean"] == pytest.approx(0.6, abs=0.1)


def test_sweep_the_counter_balance_does_not_help() -> None:
    """findings: with the counter-balance six rigid modules fall in 2 of 3 runs at gamma 10
    (none without it) and turn less at gamma 5 (-5.1 against -7.6 deg/m)."""
    assert _cell(6, 10.0, True, "rigid")["falls"] == 2
    on, off = _cell(6, 5.0, True, "rigid"), _cell(6, 5.0, False, "rigid")
    assert on["falls"] == off["falls"] == 0
    assert abs(on["deg_per_m_mean"]) < abs(off["deg_per_m_mean"])


def test_sweep_springs_let_the_joints_twist_further_but_the_loop_falls_more() -> None:
    """findings: rigid, the twisted roll joints of six modules reach 39-48 % of gamma 5 and 10
    (full motors); soft springs 52-88 %; at gamma 5 to 20 the soft loop falls in 14 of its 18
    runs, the rigid one in 7."""
    rigid = [_cell(6, g, cb, "rigid") for g in (5.0, 10.0) for cb in (True, False)]
    soft = [_cell(6, g, cb, "soft") for g in (5.0, 10.0) for cb in (True, False)]
    assert all(0.38 <= c["twist_reached"] <= 0.48 for c in rigid)
    assert all(0.52 <= c["twist_reached"] <= 0.88 for c in soft)
    falls = {
        c: sum(_cell(6, g, cb, c)["falls"] for g in (5.0, 10.0, 20.0) for cb in (True, False))
        for c in ("rigid", "soft")
    }
    assert falls == {"rigid": 7, "soft": 14}


def test_sweep_straight_rolling_in_turn_drifts_under_one_degree_a_metre() -> None:
    """findings: gamma 0 in TURN (the rolling pose): every rigid run of 6, 8 and 10 modules
    drifts under 1 deg/m."""
    rows = [r for r in _sweep()["rows"] if r["gamma"] == 0.0 and r["connectors"] == "rigid"]
    assert len(rows) == 10
    assert all(abs(r["deg_per_m"]) < 1.0 and not r["fell"] for r in rows)


def test_sweep_turning_loads_rigid_connectors_beyond_the_break_force() -> None:
    """findings: rigid, the largest connector load rises from 385 N rolling to 877 N turning
    (6 modules), 1,067 N (8) and 1,434 N (10) -- past the 600 N at which `sim faults break`
    breaks a connector; springs keep every turning load under 510 N."""
    summary = _sweep()["summary"]
    peak = {
        n: max(c["load_turn_max"] for c in summary if c["modules"] == n and c["connectors"] == k)
        for n in (6, 8, 10)
        for k in ("rigid",)
    }
    assert peak == pytest.approx({6: 876.6, 8: 1067.1, 10: 1434.3}, abs=0.1)
    assert min(peak.values()) > BREAK_FORCE
    soft = max(c["load_turn_max"] for c in summary if c["connectors"] == "soft")
    assert soft < 510.0


def test_sweep_weakened_motors_slow_the_turning_loop() -> None:
    """findings: half the torque in TURN (gamma 5, counter-balance) slows six modules from 0.74
    to 0.55 m/s (rigid) and 0.47 to 0.27 m/s (soft), and the soft loop no longer falls (0 of 3
    against 1 of 3)."""
    for connectors, full_speed, weak_speed in (("rigid", 0.74, 0.55), ("soft", 0.47, 0.27)):
        full, weak = _cell(6, 5.0, True, connectors), _cell(6, 5.0, True, connectors, weak=True)
        assert full["speed_mean"] == pytest.approx(full_speed, abs=0.01)
        assert weak["speed_mean"] == pytest.approx(weak_speed, abs=0.01)
    assert _cell(6, 5.0, True, "soft", weak=True)["falls"] == 0
    assert _cell(6, 5.0, True, "soft")["falls"] == 1


def test_sweep_eight_and_ten_modules() -> None:
    """findings: rigid with the counter-balance, eight turn at gamma 5 without falling (-7.9
    deg/m, +-0.1, at 0.99 m/s) and fall in 1 of 2 at gamma 10 and 20; ten fall in 1 of 2 at
    gamma 5 (the other +5.8 deg/m) and in both at 10 and 20, none at 10 without the
    counter-balance; with springs every run at gamma > 0 falls but one (eight, gamma 5)."""
    eight = _cell(8, 5.0, True, "rigid")
    assert eight["falls"] == 0
    assert eight["deg_per_m_mean"] == pytest.approx(-7.9, abs=0.1)
    assert eight["speed_mean"] == pytest.approx(0.99, abs=0.01)
    assert [_cell(8, g, True, "rigid")["falls"] for g in (10.0, 20.0)] == [1, 1]
    assert [_cell(10, g, True, "rigid")["falls"] for g in (5.0, 10.0, 20.0)] == [1, 2, 2]
    assert _cell(10, 5.0, True, "rigid")["deg_per_m_mean"] == pytest.approx(5.8, abs=0.1)
    assert _cell(10, 10.0, False, "rigid")["falls"] == 0
    soft = [
        r
        for r in _sweep()["rows"]
        if r["modules"] > 6 and r["connectors"] == "soft" and r["gamma"] > 0
    ]
    assert sum(1 for r in soft if not r["fell"]) == 1


def test_sweep_soft_connectors_roll_slower_and_drift_more() -> None:
    """findings: at gamma 0 six soft modules roll at 0.31 m/s against 0.62 rigid and drift
    1.4 deg/m (mean, +-0.1)."""
    soft, rigid = _cell(6, 0.0, True, "soft"), _cell(6, 0.0, True, "rigid")
    assert soft["speed_mean"] == pytest.approx(0.31, abs=0.01)
    assert rigid["speed_mean"] == pytest.approx(0.62, abs=0.01)
    assert soft["deg_per_m_mean"] == pytest.approx(1.4, abs=0.1)


def test_sweep_weakened_motors_do_not_save_gamma_10() -> None:
    """findings: at gamma 10 with half the torque, rigid falls 2 of 3 (as at full torque), soft
    3 of 3."""
    assert _cell(6, 10.0, True, "rigid", weak=True)["falls"] == 2
    assert _cell(6, 10.0, True, "rigid")["falls"] == 2
    assert _cell(6, 10.0, True, "soft", weak=True)["falls"] == 3


def test_a_rolling_module_reads_tipping_in_about_two_samples_in_five(tmp_path: Path) -> None:
    """findings: while six modules roll, a module reads TIPPING (its reading outside 0.5-1.5 g)
    in about 40 % of the samples (20 a second; between 25 and 55 % here, every module)."""
    table = tmp_path / "roll.csv"
    result = run(TurnConfig(modules=6, gamma=0.0, seconds=3.0), Outputs(csv=table))
    assert result.rolling_at is not None
    with table.open() as f:
        rows = [r for r in csv.DictReader(f) if float(r["t"]) > result.rolling_at]
    for m in range(6):
        share = sum(1 for r in rows if r[f"m{m}_orientation"] == "tipping") / len(rows)
        assert 0.25 <= share <= 0.55, (m, share)


def _lag(result: TurnResult) -> float:
    assert result.turning_at is not None and result.commanded_at is not None
    return result.turning_at - result.commanded_at


# -- long: re-derive committed cells ------------------------------------------------------------
@pytest.mark.long
@pytest.mark.parametrize(
    ("cell", "seed"),
    [
        ((6, 10.0, False, False, "rigid"), 0),
        ((6, 10.0, False, False, "rigid"), 1),
        ((6, 10.0, False, False, "rigid"), 2),
        ((6, 5.0, True, False, "soft"), 1),
        ((8, 5.0, True, False, "rigid"), 0),
        ((10, 5.0, True, False, "rigid"), 0),
    ],
)
def test_long_a_sweep_cell_is_re_derived(
    cell: tuple[int, float, bool, bool, str], seed: int
) -> None:
    row = run_cell((cell, seed))
    committed = _row(cell, seed)
    assert row["fell"] == committed["fell"]
    assert row["deg_per_s"] == pytest.approx(committed["deg_per_s"], abs=0.05)
    assert row["twist_reached"] == pytest.approx(committed["twist_reached"], abs=0.01)


@pytest.mark.long
def test_long_over_a_rolling_cycle_the_papers_program_switches_mid_fall_after_every_command() -> (
    None
):
    """findings: TURN at 8 moments 50 ms apart (gamma 5, rigid): the paper's program switched
    1 to 4 modules mid-fall after every command (22 in all), the fixed one none; no run fell."""
    results = late_study(gamma=5.0, connectors="rigid")
    counts = tally(results)
    lags = {k: [_lag(r) for r in rs] for k, rs in results.items()}
    assert all(lag == pytest.approx(1 / 30) for lag in lags["paper"])  # one control period
    assert all(0.06 <= lag <= 0.37 for lag in lags["fixed"])  # findings: 67-367 ms
    assert counts["paper"] == {
        "runs": 8,
        "runs_switched_mid_fall": 8,
        "modules_switched_mid_fall": 22,
        "falls": 0,
    }
    assert counts["fixed"]["modules_switched_mid_fall"] == 0
    assert counts["fixed"]["falls"] == 0


@pytest.mark.long
def test_long_at_gamma_10_the_papers_program_falls_after_one_command_more() -> None:
    """findings: gamma 10, rigid, no counter-balance, TURN at the same 8 moments: the paper's
    program falls after 2 commands, the fixed one after 1."""
    counts = tally(late_study(gamma=10.0, connectors="rigid", counter_balance=False))
    assert (counts["paper"]["falls"], counts["fixed"]["falls"]) == (2, 1)
    assert counts["fixed"]["modules_switched_mid_fall"] == 0
