"""One cell on a worker: run it under its limits, measure seconds and peak memory.

`run_cell` is the task Dask ships (by name: the worker imports this module and looks the study
up, so nothing heavy is pickled). The limits are a `protocol.guard.Guard` in force around the
run, which the checker's search, the samplers and the physics loop poll: a cell over its wall
time, CPU time (this process's, as ``cpu_seconds`` measures it) or memory budget comes back
``stopped`` with the budget named, not as a dead worker. Peak
memory is the worker process's resident memory, sampled every 20 ms while the cell runs (the
worker's own ~100 MB included).
"""

from __future__ import annotations

import importlib
import os
import socket
import threading
import time
from datetime import UTC, datetime
from typing import Any

from protocol.guard import BudgetError, Guard, guarded, memory_mb
from sim.errors import one_line
from sweep.studies import get

__all__ = ["PeakMemory", "run_cell"]


class PeakMemory:
    """The peak resident memory of this process while the block runs (a sampling thread)."""

    def __init__(self, every: float = 0.02) -> None:
        self.every = every
        self.peak = memory_mb()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._sample, daemon=True)

    def _sample(self) -> None:
        while not self._stop.wait(self.every):
            self.peak = max(self.peak, memory_mb())

    def __enter__(self) -> PeakMemory:
        self._thread.start()
        return self

    def __exit__(self, *_: object) -> None:
        self._stop.set()
        self._thread.join()
        self.peak = max(self.peak, memory_mb())


def run_cell(
    study: str,
    config: dict[str, Any],
    max_seconds: float | None = None,
    max_memory: float | None = None,
    limits: str = "",
    *,
    max_cpu_seconds: float | None = None,
) -> dict[str, Any]:
    """Run one cell of ``study``: its figures and ``status``, ``states``, ``seconds``,
    ``cpu_seconds``, ``peak_mb``, ``worker``, ``limits``, ``error`` and ``finished``."""
    s = get(study)
    for module in s.imports:  # once per worker: not part of the first cell's seconds
        importlib.import_module(module)
    figures: dict[str, Any] = {}
    states: int | None = None
    status, error = "ok", ""
    start, cpu = time.perf_counter(), time.process_time()
    guard = Guard(
        max_memory_mb=max_memory,
        max_seconds=max_seconds,
        max_cpu_seconds=max_cpu_seconds,
        started=start,
        cpu_started=cpu,
    )
    with PeakMemory() as peak:
        try:
            with guarded(guard):
                figures, states = s.run(config)
            reason = guard.exceeded()
            if reason is not None:  # a search that stopped early returns a partial answer
                status, error, figures = "stopped", guard.describe(reason), {}
        except BudgetError as err:
            status, error, figures = "stopped", one_line(str(err)), {}
        except MemoryError:
            status, error, figures = "stopped", "ran out of memory", {}
        except Exception as err:
            reason = guard.exceeded()
            if reason is not None:
                status, error = "stopped", guard.describe(reason)
            else:
                status, error = "error", one_line(f"{type(err).__name__}: {err}")
            figures = {}
    return {
        **figures,
        "status": status,
        "states": states if status == "ok" else None,
        "seconds": round(time.perf_counter() - start, 4),
        "cpu_seconds": round(time.process_time() - cpu, 4),
        "peak_mb": round(peak.peak, 1),
        "worker": f"{socket.gethostname()}:{os.getpid()}",
        "limits": limits,
        "error": error,
        "finished": datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
    }
