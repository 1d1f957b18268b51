"""The sweeps behind ``docs/findings.md``, run from their sweep files and printed as shown there.

``python -m sweep.findings table|verdicts [N D]|ac|charts [FOLDER]``:

- ``table``: the smallest loop-detection timeout per (n, D) (``sweeps/timeout_table.toml``);
- ``verdicts N D``: how many FRONT/BACK configurations of N modules each reading gets right
  (``sweeps/loop_verdicts_n6.toml`` and ``_n8``; other sizes computed at once by
  `specs.loop_sweeps.verdicts`);
- ``ac``: the six-port AC pass (``ac_two_modules``, then ``ac_pass_n3``, which is hours);
- ``charts``: the findings' counterexamples as sequence charts (`specs.loop_sweeps.write_charts`).

Each runs what is not yet answered into ``results/sweeps/NAME``, one cell at a time in this
process, so what is committed prints at once. The studies themselves are `specs.loop_sweeps`'
functions; this module drives them, so the arrows run from the sweep package down to specs/.
"""

from __future__ import annotations

import sys
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from specs.loop_sweeps import verdicts, write_charts
from sweep.report import render
from sweep.runner import run_sweep
from sweep.store import read_rows
from sweep.studies import READING_NAMES, get
from sweep.sweepfile import parse

__all__ = ["RESULTS", "SWEEP_FILES", "VERDICT_SWEEPS", "main", "run_sweep_file"]

ROOT = Path(__file__).resolve().parents[1]
SWEEP_FILES = ROOT / "sweeps"
RESULTS = ROOT / "results" / "sweeps"
"""The sweep files of the findings and their committed results (``results/sweeps/NAME``)."""

VERDICT_SWEEPS = {6: "loop_verdicts_n6", 8: "loop_verdicts_n8"}
"""The module counts whose verdicts are a sweep file (the others are computed here)."""

USAGE = "usage: python -m sweep.findings table | verdicts [N D] | ac | charts [FOLDER]"


def run_sweep_file(name: str, *, delay: int | None = None) -> list[dict[str, Any]]:
    """Run what is not yet answered of ``sweeps/NAME.toml`` (its cells at ``delay`` only,
    when given) into ``results/sweeps/NAME``, one cell at a time in this process; its rows.

    The same as ``rolltrack sweep run sweeps/NAME.toml --out results/sweeps/NAME --workers 0``:
    the committed cells are skipped, so this prints the committed numbers at once."""
    path = SWEEP_FILES / f"{name}.toml"
    sweep = parse(path.read_text(), name=f"sweeps/{path.name}")  # as the results record it
    cells = [c for c in sweep.cells() if delay is None or c.config.get("delay") == delay]
    run_sweep(sweep, RESULTS / name, workers=0, cells=cells)
    keys = {c.key for c in cells}
    return [r for r in read_rows(RESULTS / name) if r["key"] in keys]


def _print_verdicts(n: int, delay: int) -> None:
    """``verdicts``' counts, from the sweep file of ``n`` modules when there is one."""
    if n not in VERDICT_SWEEPS:
        for name, counts in verdicts(n, delay).items():
            print(f"{name}: {sum(counts.values())} {dict(sorted(counts.items()))}")
        return
    rows = [r for r in run_sweep_file(VERDICT_SWEEPS[n], delay=delay) if r["status"] == "ok"]
    seen = {r["configuration"]: str(r["kind"]) for r in rows}
    kinds = Counter(seen.values())
    print(f"configurations: {sum(kinds.values())} {dict(sorted(kinds.items()))}")
    for reading, name in READING_NAMES.items():
        mine = [r for r in rows if r["reading"] == reading]
        right = Counter(dict.fromkeys(kinds, 0))
        right.update(str(r["kind"]) for r in mine if r["right"])
        print(f"{name}: {sum(right.values())} of {len(mine)} {dict(sorted(right.items()))}")


def _sizes(words: Sequence[str]) -> tuple[int, int]:
    """``verdicts``' N and D (6 and 2 when not given); a bad pair is refused by name."""
    if not words:
        return 6, 2
    if len(words) != 2 or not all(w.isdigit() for w in words):
        raise ValueError(f"verdicts takes two whole numbers N D, got {' '.join(words)!r}")
    n, d = int(words[0]), int(words[1])
    if not 1 <= n <= 8 or d > 3:
        raise ValueError(f"verdicts N D: N in 1..8 and D in 0..3, got {n} {d}")
    return n, d


def main(argv: Sequence[str] | None = None) -> int:
    """Print one of the findings' sweeps; exit 2 with one line on a bad request."""
    what = list(argv if argv is not None else sys.argv[1:]) or ["table"]
    try:
        if what[0] == "table" and len(what) == 1:
            print(render(get("timeout-table"), run_sweep_file("timeout_table")))
        elif what[0] == "verdicts":
            _print_verdicts(*_sizes(what[1:]))
        elif what[0] == "charts" and len(what) <= 2:
            for path in write_charts(Path(what[1] if len(what) > 1 else "docs/loop")):
                print(path)
        elif what[0] == "ac" and len(what) == 1:  # the three-module pass is hours
            for name in ("ac_two_modules", "ac_pass_n3"):
                print(render(get("ac-pass"), run_sweep_file(name)), flush=True)
        else:
            raise ValueError(f"unknown request {' '.join(what)!r}; {USAGE}")
    except ValueError as err:
        print(f"rolltrack: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
