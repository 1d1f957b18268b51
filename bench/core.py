"""The numpy core against the Python core (issue 15, "a faster core"): ``python -m bench core``.

Two models, each explored by both cores with the flat store, safety properties only:

- the reference model of `bench.checker` (a ring of 5 bit flippers, 248,832 states,
  2,073,600 transitions; its property, "bits are bits");
- the SPIN twin of Itai-Rodeh election, N = 5, ids 1..5 (`bench.spin.run.ours_model`,
  1,364,096 states; "at most one leader"), and the same under its 5 rotations.

Every exploration runs in a fresh process (so neither core inherits the other's heap), the
cores alternate within each of `ROUNDS` rounds, and the ratio numpy/python is taken within a
round (the machine is shared: its speed drifts between rounds): states per CPU second of the
exploration (and per wall second), their ratio's median, min and max, bytes per state as the
store accounts them, and the growth of peak resident memory over the exploration per state.
Then one profile of the numpy core on the reference model says where its time goes.
"""

from __future__ import annotations

import cProfile
import json
import pstats
import subprocess
import sys
from statistics import median
from typing import Any

__all__ = ["main"]

ROUNDS = 3
"""Interleaved rounds per model: each times both cores, one after the other."""

MODELS = ("reference", "election5", "election5-rotations")

_CHILD = """
import json, sys, time
from pathlib import Path
from bench.core import model_of
from protocol.checker import check

def kb(field):
    lines = Path("/proc/self/status").read_text().splitlines()
    return int(next(x for x in lines if x.startswith(field)).split()[1])

system, props = model_of(sys.argv[1])
before = kb("VmRSS")
wall, cpu = time.perf_counter(), time.process_time()
rotations = sys.argv[1].endswith("-rotations")
result = check(system, props, core=sys.argv[2], symmetry=rotations)
cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
states = result.states
print(json.dumps({
    "core": result.exploration.core, "states": states, "transitions": result.transitions,
    "depth": result.depth, "wall": wall, "cpu": cpu, "bytes": result.bytes_per_state,
    "rss": (kb("VmHWM") - before) * 1024 / states,
    "verdicts": sorted((d.name, d.status) for d in result.discoveries.values()),
}))
"""


def model_of(name: str) -> tuple[Any, list[Any]]:
    """The system and the properties of benchmark model ``name`` (one of `MODELS`)."""
    if name == "reference":
        from bench.checker import _property, _system

        return _system(), [_property()]
    if name in ("election5", "election5-rotations"):
        from bench.spin.run import ours_model
        from specs.election import election_properties

        props = [p for p in election_properties() if p.name == "at most one leader"]
        return ours_model(5, 5), props
    raise ValueError(f"unknown benchmark model {name!r} (have: {', '.join(MODELS)})")


def _fresh(model: str, core: str) -> dict[str, Any]:
    """One exploration of ``model`` by ``core`` in a fresh process."""
    out = subprocess.run(
        [sys.executable, "-c", _CHILD, model, core], capture_output=True, text=True, check=True
    )
    found: dict[str, Any] = json.loads(out.stdout.splitlines()[-1])
    if found["core"] != core:
        raise RuntimeError(f"asked for core {core}, {found['core']} ran")
    return found


def _spread(values: list[float]) -> str:
    return f"{median(values):.2f}x ({min(values):.2f}-{max(values):.2f} over {len(values)} rounds)"


def compare(model: str, rounds: int = ROUNDS) -> None:
    """Print both cores' figures on ``model`` and the ratio numpy/python."""
    runs: dict[str, list[dict[str, Any]]] = {"python": [], "numpy": []}
    for _ in range(rounds):
        for core, found in runs.items():
            found.append(_fresh(model, core))
    first = runs["python"][0]
    for core, found in runs.items():
        same = {(r["states"], r["transitions"], r["depth"], str(r["verdicts"])) for r in found}
        if same != {
            (first["states"], first["transitions"], first["depth"], str(first["verdicts"]))
        }:
            raise RuntimeError(f"{model}: core {core} found something else: {same}")
    print(
        f"{model}: {first['states']:,} states, {first['transitions']:,} transitions, "
        f"depth {first['depth']}, {first['verdicts']}"
    )
    for core, found in runs.items():
        cpu = median(r["states"] / r["cpu"] for r in found)
        wall = median(r["states"] / r["wall"] for r in found)
        print(
            f"  core {core:6}: {cpu:,.0f} states per CPU second, {wall:,.0f} per wall second "
            f"(medians of {rounds}); {found[0]['bytes']:.1f} B/state stored, peak RSS growth "
            f"{median(r['rss'] for r in found):.0f} B/state"
        )
    pairs = list(zip(runs["numpy"], runs["python"], strict=True))
    cpu_ratio = [n["states"] / n["cpu"] / (p["states"] / p["cpu"]) for n, p in pairs]
    wall_ratio = [n["states"] / n["wall"] / (p["states"] / p["wall"]) for n, p in pairs]
    print(
        f"  ratio numpy/python: states per CPU second {_spread(cpu_ratio)}, wall "
        f"{_spread(wall_ratio)} (aims: >= 150,000 states/s on the reference model, <= 60 B/state)"
    )


PARTS = {
    "successors (arrays)": "frontier.py:_successors",
    "  of which the misses: the system's own steps, pops, pushes": "interning.py:step,pop,push",
    "deduplication (one sort)": "frontier_tables.py:distinct_rows",
    "store look-up (find_rows)": "store.py:find_rows",
    "store insertion (extend_rows)": "store.py:extend_rows",
    "properties (label_batch)": "bfs.py:label_batch",
}


def profile(model: str = "reference") -> None:
    """Where the numpy core's time goes on ``model`` (cumulative seconds under cProfile)."""
    from protocol.checker import check

    system, props = model_of(model)
    profiler = cProfile.Profile()
    profiler.enable()
    check(system, props, core="numpy")
    profiler.disable()
    stats = pstats.Stats(profiler)
    table: dict[Any, Any] = stats.stats  # type: ignore[attr-defined]
    total = max(ct for _, _, _, ct, _ in table.values())
    print(f"  profile of the numpy core on {model} ({total:.2f} s under cProfile):")
    for label, where in PARTS.items():
        path, names = where.split(":")
        seconds = sum(
            ct
            for (file, _, fn), (_, _, _, ct, _) in table.items()
            if file.endswith(path) and fn in names.split(",")
        )
        print(f"    {label:50} {seconds:6.2f} s  {100 * seconds / total:5.1f}%")


def main() -> None:
    for model in MODELS:
        compare(model)
    profile("reference")
    profile("election5")


if __name__ == "__main__":
    main()
