"""`rolltrack analyze`: exact numbers as text and JSON, and bad input refused in one line."""

from __future__ import annotations

import json

import pytest

from sim.cli import main


def run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(["analyze", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_election_prints_fractions_and_decimals(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(["election", "--modules", "4", "--ids", "4"], capsys)
    assert code == 0
    assert "expected rounds: 8/5 = 1.6" in out
    assert "P(elected within 1 round): 9/16 = 0.5625" in out
    assert "P(elected within 5 rounds): 1046529/1048576" in out
    assert "states 1,499" in out and "yes" in out.splitlines()[-1]


def test_election_json_has_rounds_within_and_counts(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(["election", "-n", "3", "--format", "json"], capsys)
    data = json.loads(out)
    assert code == 0 and data["ids"] == 3 and data["states"] == 148
    assert data["expected_rounds"]["min"]["fraction"] == "27/16"
    assert [w["rounds"] for w in data["elected_within"]] == [1, 2, 3, 4, 5]
    assert data["elected_within"][0]["min"]["fraction"] == "5/9"


def test_ringsize_prints_the_exact_error(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(["ringsize", "--modules", "4", "--ids", "3"], capsys)
    assert code == 0 and "P(final estimate wrong): 35/243" in out


def test_ringsize_sample_reports_an_interval_around_the_estimate(
    capsys: pytest.CaptureFixture[str],
) -> None:
    argv = ["ringsize", "-n", "4", "--ids", "2", "--sample", "400", "--seed", "1"]
    code, out, _ = run([*argv, "--format", "json"], capsys)
    data = json.loads(out)
    assert code == 0 and data["runs"] == 400 and data["seed"] == 1
    error = data["error"]
    assert error["low95"] < error["estimate"] == data["wrong"] / 400 < error["high95"]
    code, out, _ = run(argv, capsys)
    assert code == 0 and "400 random runs (seed 1)" in out and "95% interval" in out


def test_prism_sle_matches_the_published_value(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(["prism-sle", "-n", "5", "--ids", "3", "--format", "json"], capsys)
    data = json.loads(out)
    assert code == 0
    assert data["expected_rounds"] == data["published"] == data["closed_form"] == "27/20"


def test_a_state_budget_reached_midway_is_exit_3_naming_the_flag(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code = main(["analyze", "election", "-n", "6", "--max-states", "20000"])
    err = capsys.readouterr().err
    assert code == 3 and err.count("\n") == 1
    assert "stopped early at --max-states" in err and "Traceback" not in err


def test_compose_reports_the_composed_error(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(["compose", "-n", "3", "--ids", "2", "--quiet", "1", "--delay", "0"], capsys)
    assert code == 0 and "1/4" in out


@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (["election", "--modules", "1"], "--modules must be at least 2, got 1"),
        (["ringsize", "--modules", "4", "--ids", "0"], "--ids must be at least 1"),
        (["ringsize", "--modules", "4", "--ids", "x"], "invalid int value"),
        (["election", "--modules", "40", "--ids", "16"], "16^40 first draws"),
        (["election", "--modules", "1000000000"], "more than --max-states"),
        (
            ["compose", "-n", "3", "--ids", "2", "--quiet", "0", "--delay", "0"],
            "--quiet must be at least 1",
        ),
        (["ringsize", "-n", "4", "--ids", "2", "--sample", "0"], "--sample must be at least 1"),
        (["ringsize", "-n", "6", "--ids", "10000000", "--sample", "3"], "up to 64 modules"),
        (["election", "-n", "3", "--ids", "1"], "no leader is ever elected"),
        (["prism-sle", "-n", "3", "--ids", "1"], "no leader is ever elected"),
        (["prism-sle", "-n", "1", "--ids", "2"], "--modules must be at least 2"),
        (["election", "-n", "2", "--ids", "300"], "up to 16 ids"),
        (["election", "-n", "3", "--links", "unordered", "--rounds", "none"], "drift apart"),
        (["ringsize", "-n", "4", "--ids", "2", "--sample", "5", "--links", "unordered"], "fifo"),
        (["ringsize", "-n", "1", "--ids", "2", "--sample", "5"], "--modules must be at least 2"),
    ],
)
def test_bad_input_is_one_line_and_exit_code_two(
    argv: list[str], says: str, capsys: pytest.CaptureFixture[str]
) -> None:
    try:
        code = main(["analyze", *argv])
    except SystemExit as stop:  # argparse's own errors
        code = int(stop.code or 0)
    _, err = capsys.readouterr()
    assert code == 2
    lines = err.strip().splitlines()
    assert says in lines[-1] and "Traceback" not in err
    assert len([line for line in lines if line.startswith("rolltrack")]) == 1
