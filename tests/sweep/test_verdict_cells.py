"""The ``loop-verdicts`` study re-derives committed cells exactly: every figure and the number
of states. Its cells explore with edges and no properties (what the state space settles to
needs no property decided); the committed rows were computed deciding the loop properties
too, so equal rows show the shortcut changes nothing a cell reports."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from sweep import studies
from sweep.store import read_rows

ROOT = Path(__file__).resolve().parents[2]
N6 = ROOT / "results" / "sweeps" / "loop_verdicts_n6"
FIGURES = studies.get("loop-verdicts").figures


def _cheapest_of_each_kind() -> list[dict[str, Any]]:
    """Per (reading, D, kind of configuration) the committed cell with fewest states."""
    best: dict[tuple[Any, ...], dict[str, Any]] = {}
    for row in read_rows(N6):
        if row["status"] != "ok":
            continue
        group = (row["reading"], row["delay"], row["kind"])
        if group not in best or row["states"] < best[group]["states"]:
            best[group] = row
    return [best[g] for g in sorted(best)]


ROWS = _cheapest_of_each_kind()


def test_the_sample_covers_every_reading_delay_and_kind() -> None:
    assert {(r["reading"], r["delay"]) for r in ROWS} == {
        (reading, d) for reading in studies.READING_NAMES for d in (1, 2)
    }
    assert len({r["kind"] for r in ROWS}) == 6
    assert sum(not r["right"] for r in ROWS) >= 10  # wrong verdicts among them, not only right


@pytest.mark.parametrize("row", ROWS, ids=lambda r: f"{r['reading']}-D{r['delay']}-{r['kind']}")
def test_a_committed_cell_is_re_derived_exactly(row: dict[str, Any]) -> None:
    cell = {k: row[k] for k in ("modules", "delay", "reading", "configuration")}
    figures, states = studies.get("loop-verdicts").run(cell)
    assert states == row["states"]
    assert {k: figures[k] for k in FIGURES} == {k: row[k] for k in FIGURES}
