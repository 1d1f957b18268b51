"""``rolltrack check recovery|modes|controller`` and ``rolltrack analyze recovery``."""

from __future__ import annotations

import json

import pytest

from sim.cli import main


def test_check_recovery_exits_1_on_the_paper_and_0_on_the_fixed_reading(capsys) -> None:
    assert main(["check", "recovery", "-n", "3", "--delay", "1", "--period", "3"]) == 1
    assert "ends only after every module performed the last step" in capsys.readouterr().out
    fixed = ["check", "recovery", "-n", "3", "--delay", "1", "--reading", "fixed"]
    assert main([*fixed, "--faults", "loss,dup"]) == 0


def test_check_recovery_shows_the_wrong_size_and_two_leaders(capsys) -> None:
    assert (
        main(["check", "recovery", "-n", "4", "--delay", "1", "--size", "3", "--advance", "return"])
        == 1
    )
    assert "no row outside the table" in capsys.readouterr().out
    two = ["check", "recovery", "-n", "4", "--delay", "1", "--reading", "fixed"]
    assert main([*two, "--size", "2", "--leaders", "0,2", "--format", "json"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert "skew at most one step" in data["traces"]


def test_check_modes_reads_pseudocode_1_literally_by_default(capsys) -> None:
    assert main(["check", "modes", "-n", "3"]) == 1
    assert "no gait on a fallen loop" in capsys.readouterr().out
    assert main(["check", "modes", "-n", "3", "--reading", "fixed", "--commands", "TURN"]) == 0


def test_check_controller_holds_for_the_fixed_program_and_not_for_the_papers(capsys) -> None:
    assert main(["check", "controller", "-n", "3", "--open"]) == 0
    assert main(["check", "controller", "-n", "3", "--paper"]) == 1
    assert "a fall is recovered" in capsys.readouterr().out


def test_analyze_recovery_gives_the_worst_case_and_the_expected_time(capsys) -> None:
    assert main(["analyze", "recovery", "-n", "6", "--reading", "fixed", "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["worst_ticks"] == data["formula"] == 70
    assert main(["analyze", "recovery", "-n", "4", "--advance", "return", "--loss", "1/10"]) == 0
    out = capsys.readouterr().out
    assert "ends with probability" in out and "no retransmission" in out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["analyze", "recovery", "-n", "1"], "--modules must be at least 2, got 1"),
        (["analyze", "recovery", "-n", "4", "--loss", "x"], "--loss needs a fraction"),
        (
            ["analyze", "recovery", "-n", "4", "--loss", "1"],
            "--loss must be at least 0 and below 1",
        ),
        (["analyze", "recovery", "-n", "4", "--steps", "0"], "--steps must be at least 1, got 0"),
        (["check", "recovery", "-n", "3", "--faults", "fire"], "unknown faults"),
        (["check", "recovery", "-n", "3", "--leaders", "9"], "leaders [9] must be modules"),
        (["check", "modes", "-n", "3", "--commands", "JUMP"], "--commands takes TURN"),
        (["check", "controller", "-n", "3", "--sources", "x"], "--sources takes"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(argv: list[str], message: str, capsys) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err


def test_the_demo_charts_every_recovery_and_mode_finding(tmp_path) -> None:
    from specs.recovery_charts import write_charts

    written = write_charts(tmp_path)
    charts = [p for p in written if p.suffix == ".svg"]
    assert len(charts) == 6 and all(p.read_text().startswith("<svg") for p in charts)
