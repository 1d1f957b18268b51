"""Success rates of the recovery: both sides x every module as leader x seeds, per table and size.

`recover_sweep` runs `sim.scenarios.recover.run` over a grid, in worker processes (each run
builds its own pybullet world), and `summarise` counts successes per (table, side, leader
kind) and gives the time to stand. Leaders are either told by the checker's oracle (every
module in turn: ``leaders="all"``) or elected by the program (``leaders="elected"``, one run
per seed). Used by the long tests (`tests/sim/test_recover_sweep.py`) and the benchmark.

Examples
--------
>>> rows = [{"table": "repaired", "side": "left", "elected": False, "leader": 0,
...          "success": True, "time_to_stand": 37.5},
...         {"table": "repaired", "side": "left", "elected": False, "leader": 1,
...          "success": False, "time_to_stand": None}]
>>> group = summarise(rows)[0]
>>> group["successes"], group["runs"], group["failed_leaders"]
(1, 2, [1])
"""

from __future__ import annotations

import statistics
from collections.abc import Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any, Literal

__all__ = ["recover_sweep", "summarise"]

LeaderKind = Literal["all", "elected"]


def _one(options: dict[str, Any]) -> dict[str, Any]:
    from sim.scenarios.recover import RecoverConfig, run

    result = run(RecoverConfig(**options))
    return result.to_json()


def grid(
    modules: int,
    table: str | None,
    *,
    sides: Sequence[str] = ("left", "right"),
    leaders: LeaderKind = "all",
    seeds: Iterable[int] = (0,),
    torque: float | None = None,
) -> list[dict[str, Any]]:
    """The fields of every run's `sim.scenarios.configs.RecoverConfig`."""
    runs = []
    for seed in seeds:
        for side in sides:
            chosen: list[int | None] = list(range(modules)) if leaders == "all" else [None]
            for leader in chosen:
                runs.append(
                    {
                        "modules": modules,
                        "table": table,
                        "side": side,
                        "leader": leader,
                        "seed": seed,
                        "torque": torque,
                    }
                )
    return runs


def recover_sweep(
    modules: int,
    table: str | None,
    *,
    sides: Sequence[str] = ("left", "right"),
    leaders: LeaderKind = "all",
    seeds: Iterable[int] = (0,),
    torque: float | None = None,
    processes: int = 2,
) -> list[dict[str, Any]]:
    """Every run's summary (`sim.scenarios.recover.RecoverResult.to_json`), in grid order."""
    runs = grid(modules, table, sides=sides, leaders=leaders, seeds=seeds, torque=torque)
    if processes <= 1:
        return [_one(r) for r in runs]
    with ProcessPoolExecutor(max_workers=processes) as pool:
        return list(pool.map(_one, runs))


def summarise(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Successes per (table, side, leader kind), with the median and range of the stand time."""
    groups: dict[tuple[str, str, bool], list[dict[str, Any]]] = {}
    for row in rows:
        groups.setdefault((row["table"], row["side"], row["elected"]), []).append(row)
    out = []
    for (table, side, elected), members in groups.items():
        stands = [r["time_to_stand"] for r in members if r["success"]]
        failed = {r["leader"] for r in members if not r["success"] and r.get("leader") is not None}
        out.append(
            {
                "table": table,
                "side": side,
                "leader": "elected" if elected else "oracle, every module",
                "runs": len(members),
                "successes": sum(1 for r in members if r["success"]),
                "stand_median": statistics.median(stands) if stands else None,
                "stand_min": min(stands) if stands else None,
                "stand_max": max(stands) if stands else None,
                "failed_leaders": sorted(failed),
            }
        )
    return out
