"""``python -m sim.commands.turn_sweep OUT.json``: the turning sweep from the shell.

The command-line adapter of `sim.scenarios.turn_sweep.run_sweep` (the sweep itself, its cells
and its JSON are there): ``--workers W`` processes, ``--modules N ...`` only those loop sizes,
``--resume ROWS.jsonl`` keeps the rows already run.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from sim.scenarios.turn_sweep import DEFAULT_WORKERS, run_sweep

__all__ = ["main"]


def main(argv: Sequence[str] | None = None) -> int:
    """Run the sweep and write ``OUT.json`` (rows and summary)."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("out", type=Path)
    parser.add_argument("--workers", type=int, default=DEFAULT_WORKERS)
    parser.add_argument("--modules", type=int, nargs="*", default=None)
    parser.add_argument("--resume", type=Path, default=None, help="rows already run (.jsonl)")
    args = parser.parse_args(argv)
    run_sweep(args.out, workers=args.workers, modules=args.modules, resume=args.resume)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
