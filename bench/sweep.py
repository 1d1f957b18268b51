"""Sweep benchmark (issue 18): one sweep of at least 40 cells on a LocalCluster of two worker
processes against one worker, in the same run, and the scheduler's overhead per cell.

The cells are ``loop-verdicts`` on every FRONT/BACK configuration of 5 modules at D = 1 under
each of the four readings (80 cells, tenths of a second each). Each cluster is started and
warmed (the study's modules imported on every worker) before the clock starts, so the times
are of the cells and their scheduling, not of process start-up (reported apart). Overhead per
cell: the one-worker wall time less the cells' own seconds, per cell; and the wall time per
cell of 200 empty ``calibrate`` cells on two workers (a round trip through the scheduler, the
result fetched and a row written). On a machine shared with other work the wall times follow
the load: the CPU seconds of the cells are printed beside them, and 40 ``calibrate`` cells of
0.4 s of wall time each (they end on time whatever CPU they get) show the speed-up the
scheduler delivers when two cores are free.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path
from typing import Any

from sweep.runner import Progress, Summary, local_cluster, run_sweep
from sweep.store import read_rows
from sweep.sweepfile import Sweep, parse

__all__ = ["CELLS", "main"]

CELLS = parse(
    'study = "loop-verdicts"\n[grid]\nmodules = 5\ndelay = 1\nreading = "all"\n'
    'configuration = "all"\n'
)
EMPTY = parse('study = "calibrate"\n[grid]\nbusy = 0\nindex = "0..199"\n')
FIXED = parse('study = "calibrate"\n[grid]\nbusy = 0.4\nindex = "0..39"\n')
"""40 cells that each spin for 0.4 s of wall time, however much CPU they get: the speed-up the
scheduler gives when the cores are free, on a machine where they are not."""


def _warm(study: str) -> None:
    import importlib

    from sweep.studies import get

    for module in get(study).imports:
        importlib.import_module(module)


def _timed(sweep: Sweep, workers: int, out: Path) -> tuple[float, float, Summary, float]:
    """Start-up seconds, wall seconds of the sweep, its summary and the cells' CPU seconds."""
    quiet = open(os.devnull, "w")  # noqa: SIM115 - closed below
    start = time.perf_counter()
    with local_cluster(workers) as client:
        client.wait_for_workers(workers)
        client.run(_warm, sweep.study.name)
        startup = time.perf_counter() - start
        begin = time.perf_counter()
        summary = run_sweep(sweep, out, client=client, progress=Progress(_empty(), stream=quiet))
        wall = time.perf_counter() - begin
    quiet.close()
    cpu = sum(float(r["cpu_seconds"] or 0) for r in read_rows(out))
    return startup, wall, summary, cpu


def _empty() -> Summary:
    return Summary(cells=0, skipped=0)


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        cells = len(CELLS.cells())
        results: dict[int, tuple[float, float, Summary, float]] = {}
        for workers in (1, 2):
            results[workers] = _timed(CELLS, workers, root / f"w{workers}")
        _, wall1, one, _ = results[1]
        _, wall2, two, _ = results[2]
        assert one.ok == two.ok == cells, (one, two)
        for workers, (startup, wall, summary, cpu) in results.items():
            print(
                f"loop-verdicts n=5 D=1, {cells} cells, {workers} worker(s): {wall:.1f} s wall "
                f"(cells {summary.cell_seconds:.1f} s on their workers, {cpu:.1f} s CPU); "
                f"cluster start-up {startup:.1f} s"
            )
        overhead = (wall1 - one.cell_seconds) / cells
        print(f"speed-up, two workers over one: {wall1 / wall2:.2f}x")
        print(f"overhead per cell, one worker: {overhead * 1000:.1f} ms (wall less cell seconds)")
        _, wall, empty, _ = _timed(EMPTY, 2, root / "empty")
        per = wall / empty.finished
        print(
            f"empty cells, two workers: {empty.finished} in {wall:.2f} s: "
            f"{per * 1000:.1f} ms per cell"
        )
        fixed = {k: _timed(FIXED, k, root / f"fixed{k}")[1] for k in (1, 2)}
        print(
            f"40 cells of 0.4 s wall each: {fixed[1]:.1f} s on one worker, {fixed[2]:.1f} s on "
            f"two: {fixed[1] / fixed[2]:.2f}x"
        )
        load: Any = os.getloadavg()
        print(f"load average during the run: {load[0]:.1f} (on {os.cpu_count()} cores)")


if __name__ == "__main__":
    main()
