"""The loop-detection outputs of ``make demo``: verdict grid and table on a small ring."""

from __future__ import annotations

from pathlib import Path

from sim.demo import STEPS
from sim.loop_figures import _markdown, verdict_grid
from specs.loop_sweeps import verdicts


def test_the_verdict_table_counts_each_reading_against_each_kind(tmp_path: Path) -> None:
    found = verdicts(3, 1)
    table = _markdown(found).splitlines()
    total = found["configurations"].total()
    assert table[0].startswith("| reading |") and table[0].endswith("| all |")
    rows = {line.split(" | ")[0].lstrip("| "): line for line in table[2:]}
    assert rows["paper"].endswith(f"| 1/{total} |")  # the rolling loop only
    assert rows["fixed"].endswith(f"| {total}/{total} |")
    png = verdict_grid(found, tmp_path / "grid.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_demo_runs_loop_detection_after_the_checker() -> None:
    names = list(STEPS)
    assert names.index("loop") == names.index("checker") + 1
