"""The committed tables of docs/findings.md against what their sweep files give.

The timeout table (Loop detection) is ``sweeps/timeout_table.toml``; its cheap cells (n <= 4,
every D: a few seconds) are run here through the sweep, one by one, and every committed
number but the seconds must be what the sweep's report prints. The other cells are re-derived
by ``tests/specs/test_loop_table.py`` under ``make test-long``, or by
``rolltrack sweep run sweeps/timeout_table.toml``.
"""

from __future__ import annotations

import re
from pathlib import Path

from sweep.report import render
from sweep.runner import run_sweep
from sweep.store import read_rows
from sweep.sweepfile import load

ROOT = Path(__file__).resolve().parents[2]
FINDINGS = ROOT / "docs" / "findings.md"
ROW = re.compile(
    r"^(\| (\d+) \| (\d+) \| \d+ \| \d+ \| [^|]+ \| \d+ \| [\d,]+ \|) [\d.]+ \|$", re.M
)


def _loop_section() -> str:
    text = FINDINGS.read_text()
    start = text.index("## Loop detection")
    return text[start : text.find("\n## ", start + 3)]


def committed() -> dict[tuple[int, int], str]:
    """The committed timeout table's rows without their seconds, by (n, D)."""
    return {(int(n), int(d)): row for row, n, d in ROW.findall(_loop_section())}


def test_the_timeout_sweep_file_has_exactly_the_committed_cells() -> None:
    sweep = load(ROOT / "sweeps" / "timeout_table.toml")
    cells = {(c.config["modules"], c.config["delay"]) for c in sweep.cells()}
    assert cells == set(committed()) == {(n, d) for n in range(2, 9) for d in (1, 2, 3)}


def test_the_committed_timeout_table_is_what_the_sweep_gives_on_its_cheap_cells(
    tmp_path: Path,
) -> None:
    sweep = load(ROOT / "sweeps" / "timeout_table.toml")
    cheap = [c for c in sweep.cells() if c.config["modules"] <= 4]
    summary = run_sweep(sweep, tmp_path / "out", workers=0, cells=cheap)
    assert summary.ok == len(cheap) == 9
    printed = ROW.findall(render(sweep.study, read_rows(tmp_path / "out")))
    rows = {(int(n), int(d)): row for row, n, d in printed}
    assert set(rows) == {(n, d) for n in (2, 3, 4) for d in (1, 2, 3)}
    table = committed()
    for cell, row in rows.items():
        assert table[cell] == row, cell
