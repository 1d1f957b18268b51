"""Success rate of the snake over seeds and starting poses, and each phase's spread.

`snake_sweep` runs `sim.scenarios.snake.run` over sides x bends x seeds (the seed draws the
program's coin flips and, with a bend, the starting joints), in worker processes if asked
(each run builds its own pybullet world); `summarise` counts the successes and gives each
phase's median, smallest and largest seconds over the runs that succeeded.

Examples
--------
>>> rows = [{"success": True, "phases": {"curl": 2.0, "roll": 1.0}, "time_to_roll": 40.0},
...         {"success": True, "phases": {"curl": 2.2, "roll": 1.2}, "time_to_roll": 41.0},
...         {"success": False, "phases": {"curl": None, "roll": None}, "time_to_roll": None}]
>>> s = summarise(rows)
>>> s["successes"], s["runs"], s["phases"]["curl"], s["time_to_roll"]
(2, 3, (2.1, 2.0, 2.2), (40.5, 40.0, 41.0))
"""

from __future__ import annotations

import statistics
from collections.abc import Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any

__all__ = ["grid", "snake_sweep", "summarise"]

Spread = tuple[float, float, float] | None
"""Median, smallest and largest, or None if no run succeeded."""


def _one(options: dict[str, Any]) -> dict[str, Any]:
    from sim.scenarios.snake import SnakeConfig, run

    return run(SnakeConfig(**options)).to_json()


def grid(
    modules: int,
    *,
    sides: Sequence[str] = ("left", "right"),
    bends: Sequence[float] = (0.0,),
    seeds: Iterable[int] = (0,),
    **options: Any,
) -> list[dict[str, Any]]:
    """The fields of every run's `sim.scenarios.configs.SnakeConfig` (``options`` go to every
    run: ``torque``, ``table``...)."""
    return [
        {"modules": modules, "side": side, "bend": bend, "seed": seed, **options}
        for seed in seeds
        for side in sides
        for bend in bends
    ]


def snake_sweep(runs: Sequence[dict[str, Any]], *, processes: int = 1) -> list[dict[str, Any]]:
    """Every run's summary (`sim.scenarios.snake.SnakeResult.to_json`), in ``runs`` order."""
    if processes <= 1:
        return [_one(r) for r in runs]
    with ProcessPoolExecutor(max_workers=processes) as pool:
        return list(pool.map(_one, runs))


def _spread(values: Sequence[float]) -> Spread:
    if not values:
        return None
    return (round(statistics.median(values), 3), min(values), max(values))


def summarise(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Successes out of runs, and the spread of each phase and of power-up to rolling."""
    good = [r for r in rows if r["success"]]
    names = list(rows[0]["phases"]) if rows else []
    return {
        "runs": len(rows),
        "successes": len(good),
        "phases": {n: _spread([r["phases"][n] for r in good]) for n in names},
        "time_to_roll": _spread([r["time_to_roll"] for r in good]),
    }
