"""Per-cell limits: a cell over its CPU-time budget comes back stopped, naming the budget."""

from __future__ import annotations

from pathlib import Path

import pytest

from sim.cli import main
from sweep.store import read_rows
from sweep.sweepfile import parse
from sweep.worker import run_cell

SPIN = 'study = "calibrate"\n[grid]\nbusy = 30\nindex = 0\n'
"""A cell that keeps one core busy for 30 s, unless a limit stops it first."""


def test_a_cell_over_its_cpu_budget_is_stopped_with_the_budget_named(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    sweep = tmp_path / "spin.toml"
    sweep.write_text(SPIN + "[limits]\nmax_cpu_seconds = 0.2\nmax_seconds = 120\n")
    out = tmp_path / "out"
    assert main(["sweep", "run", str(sweep), "--out", str(out), "--workers", "0"]) == 3
    (row,) = read_rows(out)
    assert row["status"] == "stopped" and row["value"] is None
    assert row["error"] == "stopped after 0.2 CPU s (the CPU time budget)"
    assert row["limits"] == "max_seconds=120.0;max_memory=;max_cpu_seconds=0.2"
    assert 0.2 <= row["cpu_seconds"] < 10  # stopped at its budget, long before 30 s
    capsys.readouterr()
    # the same limits: not run again, but still stopped (exit 3); another budget: run again
    assert main(["sweep", "run", str(sweep), "--out", str(out), "--workers", "0"]) == 3
    said = capsys.readouterr().out
    assert "0 run now, 1 done before" in said
    assert "0 stopped by a limit (and 1 before, not run again under the same limits)" in said
    sweep.write_text(SPIN + "[limits]\nmax_cpu_seconds = 0.1\nmax_seconds = 120\n")
    assert main(["sweep", "run", str(sweep), "--out", str(out), "--workers", "0"]) == 3
    assert "1 run now, 0 done before" in capsys.readouterr().out


def test_limits_without_a_cpu_budget_are_recorded_as_before() -> None:
    """Rows committed before the CPU budget existed keep matching their sweep's limits."""
    text = SPIN + "[limits]\nmax_seconds = 1800\n"
    assert parse(text).limits.text() == "max_seconds=1800.0;max_memory="


def test_run_cell_stops_on_cpu_not_on_a_wall_budget_it_is_within() -> None:
    row = run_cell(
        "calibrate", {"busy": 30, "index": 3, "fail": False}, 120, None, max_cpu_seconds=0.1
    )
    assert row["status"] == "stopped" and "CPU time budget" in row["error"]
