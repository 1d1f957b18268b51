"""The turning sweep: heading rate and falls against gamma for 6, 8 and 10 modules.

`run_sweep` (from the shell: ``python -m sim.commands.turn_sweep OUT.json [--workers W]``)
runs every cell of `CELLS` (each `SEEDS` seeds, `SECONDS` of turning) and writes one JSON row
per run; `summarise` turns the rows into one line per cell (mean and spread of the heading
rate, falls out of runs). `sim.turn_figures` draws the committed figures from the JSON
(``docs/turning``).
"""

from __future__ import annotations

import itertools
import json
import os
from collections.abc import Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "CELLS",
    "DEFAULT_WORKERS",
    "SECONDS",
    "SEEDS",
    "Cell",
    "cells",
    "run_cell",
    "run_sweep",
    "seeds",
    "summarise",
    "write",
]

SECONDS = 6.0
SEEDS = (0, 1, 2)
MODULES = (6, 8, 10)
GAMMAS = (0.0, 5.0, 10.0, 20.0)
CONNECTORS = ("rigid", "soft")
REFINE = (2.5, 7.5, 12.5, 15.0, 17.5)
"""Further gammas for six rigid modules without the counter-balance: where turning ends."""
DEFAULT_WORKERS = min(2, os.cpu_count() or 1)
"""Worker processes of a sweep unless told: two, or one on a one-core machine."""

Cell = tuple[int, float, bool, bool, str]
"""(modules, gamma, counter_balance, weak_motors, connectors)."""


def cells() -> Iterator[Cell]:
    """Every cell: for six modules gammas x counter-balance x connectors, then weakened
    motors; for 8 and 10 the gammas with the counter-balance, and gamma 10 without (the
    machine is shared: a 10-module run with springs is slower than real time)."""
    for g, cb, c in itertools.product(GAMMAS, (True, False), CONNECTORS):
        yield (6, g, cb, False, c)
    for g, c in itertools.product(GAMMAS[1:3], CONNECTORS):
        yield (6, g, True, True, c)
    for g in REFINE:
        yield (6, g, False, False, "rigid")
    for n in MODULES[1:]:
        for g, c in itertools.product(GAMMAS, CONNECTORS):
            yield (n, g, True, False, c)
        for c in CONNECTORS:
            yield (n, 10.0, False, False, c)


def seeds(cell: Cell) -> tuple[int, ...]:
    """Three seeds for six modules, two for larger loops."""
    return SEEDS if cell[0] == 6 else SEEDS[:2]


CELLS = tuple(cells())


def run_cell(job: tuple[Cell, int]) -> dict[str, Any]:
    """One run of a cell at a seed, as a JSON row."""
    from sim.scenarios.turn import TurnConfig, run

    (n, gamma, cb, weak, connectors), seed = job
    result = run(
        TurnConfig(
            modules=n,
            gamma=gamma,
            counter_balance=cb,
            weak_motors=weak,
            connectors=connectors,
            seconds=SECONDS,
            seed=seed,
        )
    )
    row = result.to_json()
    row["track"] = [[round(x, 3), round(y, 3)] for x, y in result.track]
    return row


def summarise(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """One line per cell: runs, falls, mean and standard deviation of deg/s and deg/m over
    the runs that did not fall, mean |deg/m|, mean twist reached and loads."""
    groups: dict[Cell, list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault(_key(r), []).append(r)
    out = []
    for key, runs in sorted(groups.items()):
        kept = [r for r in runs if not r["fell"]]
        rate = np.array([r["deg_per_s"] for r in kept]) if kept else np.zeros(0)
        per_m = np.array([r["deg_per_m"] for r in kept]) if kept else np.zeros(0)
        out.append(
            {
                "modules": key[0],
                "gamma": key[1],
                "counter_balance": key[2],
                "weak_motors": key[3],
                "connectors": key[4],
                "runs": len(runs),
                "falls": len(runs) - len(kept),
                "deg_per_s_mean": _round(rate.mean()) if len(rate) else None,
                "deg_per_s_std": _round(rate.std()) if len(rate) else None,
                "deg_per_m_mean": _round(per_m.mean()) if len(per_m) else None,
                "abs_deg_per_m_mean": _round(np.abs(per_m).mean()) if len(per_m) else None,
                "speed_mean": _round(np.mean([r["speed"] for r in kept])) if kept else None,
                "twist_reached": _round(np.mean([r["twist_reached"] for r in runs])),
                "load_turn_max": _round(max(r["load_turn"] for r in runs)),
                "load_roll_max": _round(max(r["load_roll"] for r in runs)),
                "rtf_mean": _round(np.mean([r["real_time_factor"] for r in runs])),
            }
        )
    return out


def _key(row: dict[str, Any]) -> Cell:
    return (
        row["modules"],
        float(row["gamma"]),
        row["counter_balance"],
        row["weak_motors"],
        row["connectors"],
    )


def _round(v: float | np.floating[Any]) -> float:
    return round(float(v), 3)


def run_sweep(
    out: Path,
    *,
    workers: int = DEFAULT_WORKERS,
    modules: Sequence[int] | None = None,
    resume: Path | None = None,
) -> None:
    """Run the sweep and write ``out`` (rows and summary); each row is also appended, as it
    arrives, to ``out`` with the suffix ``.jsonl``. ``modules`` (when given and not empty)
    keeps only the cells of those loop sizes; ``resume`` is a ``.jsonl`` of rows already run,
    which are kept and not run again."""
    rows: list[dict[str, Any]] = []
    if resume is not None:
        rows = [json.loads(line) for line in resume.read_text().splitlines() if line]
    done = {(_key(r), r["seed"]) for r in rows}
    jobs = [
        (c, s)
        for c in CELLS
        for s in seeds(c)
        if (not modules or c[0] in modules) and (c, s) not in done
    ]
    jobs.sort(key=lambda job: job[0][0])  # the cheap small loops first
    out.parent.mkdir(parents=True, exist_ok=True)
    partial = out.with_suffix(".jsonl")
    with ProcessPoolExecutor(workers) as pool, partial.open("a") as log:
        for row in pool.map(run_cell, jobs):
            rows.append(row)
            log.write(json.dumps(row) + "\n")
            log.flush()
    write(out, rows)


def write(out: Path, rows: Sequence[dict[str, Any]]) -> None:
    """The sweep's JSON: settings, every run's row and the per-cell summary."""
    data = {"seconds": SECONDS, "seeds": list(SEEDS), "rows": rows, "summary": summarise(rows)}
    out.write_text(json.dumps(data, indent=1) + "\n")
