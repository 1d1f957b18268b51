"""``rolltrack sweep report --plot`` draws every committed study's plot, and rates at 0 and 1.

A rate of 0 of n or n of n once crashed the plot: floating point put Wilson's upper end of
10/10 a hair below 1, so the error bar's length came out negative (matplotlib refuses it).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from sweep.report import plot
from sweep.store import read_rows, study_of
from sweep.studies import get

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "results" / "sweeps"
PNG = b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    "name", sorted(p.name for p in RESULTS.iterdir() if p.is_dir()) if RESULTS.is_dir() else []
)
def test_every_committed_sweep_draws_its_plot(name: str, tmp_path: Path) -> None:
    folder = RESULTS / name
    drawn = plot(study_of(folder), read_rows(folder), tmp_path / "plot.png")
    assert drawn is not None and drawn.read_bytes().startswith(PNG), name


@pytest.mark.parametrize("runs", [1, 8, 10, 13, 25])
def test_recovery_rates_of_none_and_all_are_drawn(runs: int, tmp_path: Path) -> None:
    base = {"status": "ok", "modules": 10, "table": "planned", "torque": None, "seed": 0}
    rows = [
        {**base, "side": side, "leader": i, "success": side == "left", "time_to_stand": 33.1}
        for side in ("left", "right")
        for i in range(runs)
    ]
    drawn = plot(get("recover"), rows, tmp_path / "rates.png")
    assert drawn is not None and drawn.read_bytes().startswith(PNG)
