"""Run a sweep's cells as Dask tasks and stream each finished cell into its results file.

A ``LocalCluster`` of ``workers`` processes (one thread each, on loopback, no dashboard) by
default, or the scheduler at ``scheduler`` (its workers need rolltrack installed). Every cell is
one task (`sweep.worker.run_cell`); cells already answered in the output are skipped. A worker
that dies mid-cell loses only that cell: the scheduler hands it to another worker (up to
``distributed.scheduler.allowed-failures`` times, then it is recorded ``killed``). Ctrl-C
cancels what is still running: the file holds every cell finished so far, complete rows only
(`sweep.store`). ``workers=0`` runs the cells one after another in this process, without Dask
(the serial reference).
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import contextlib
import importlib
import itertools
import logging
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from protocol.guard import interrupted
from sweep.errors import SweepError
from sweep.store import Store
from sweep.sweepfile import Cell, Sweep
from sweep.worker import run_cell

__all__ = ["Progress", "Summary", "local_cluster", "run_sweep"]

OnResult = Callable[[dict[str, Any]], None]


@dataclass
class Summary:
    """What a run did."""

    cells: int
    skipped: int
    ok: int = 0
    stopped: int = 0
    failed: int = 0
    wall: float = 0.0
    cell_seconds: float = 0.0
    interrupted: bool = False
    stopped_before: int = 0
    """Skipped cells whose answer in the file is ``stopped`` (under these limits): the sweep
    is not complete until a larger budget runs them."""
    lost: int = 0
    """Cells not run because the scheduler went away (not written: a re-run does them)."""

    @property
    def finished(self) -> int:
        return self.ok + self.stopped + self.failed


class Progress:
    """Cells done, failed and the time left, on stderr: one rewritten line on a terminal,
    a line every ``every`` seconds otherwise."""

    def __init__(
        self, summary: Summary, *, stream: TextIO | None = None, every: float = 30.0
    ) -> None:
        self.summary = summary
        self.stream = stream if stream is not None else sys.stderr
        self.every = every
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.start = time.perf_counter()
        self.last = self.start

    def line(self) -> str:
        s = self.summary
        todo = s.cells - s.skipped
        elapsed = time.perf_counter() - self.start
        left = todo - s.finished
        eta = "--" if not s.finished else _clock(elapsed / s.finished * left)
        skipped = f" ({s.skipped} done before)" if s.skipped else ""
        stopped = f", {s.stopped} stopped" if s.stopped else ""
        return (
            f"sweep: {s.finished + s.skipped}/{s.cells} cells{skipped}, {s.failed} failed"
            f"{stopped}, {_clock(elapsed)} elapsed, ETA {eta}"
        )

    def update(self, *, final: bool = False) -> None:
        now = time.perf_counter()
        if self.tty:
            end = "\n" if final else ""
            print(f"\r{self.line()}\033[K", end=end, file=self.stream, flush=True)
        elif final or now - self.last >= self.every:
            print(self.line(), file=self.stream, flush=True)
        else:
            return
        self.last = now


def _clock(seconds: float) -> str:
    seconds = max(0, round(seconds))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


def run_sweep(
    sweep: Sweep,
    out: Path,
    *,
    workers: int = 2,
    scheduler: str | None = None,
    client: Any = None,
    cells: Sequence[Cell] | None = None,
    progress: Progress | None = None,
    stream: TextIO | None = None,
    on_result: OnResult | None = None,
) -> Summary:
    """Run the cells of ``sweep`` (or ``cells`` of it) not yet answered in ``out``."""
    store = Store.open(out, sweep)
    limits = sweep.limits.text()
    every = list(cells) if cells is not None else sweep.cells()
    todo = [c for c in every if not store.done(c, limits)]
    summary = Summary(cells=len(every), skipped=len(every) - len(todo))
    pending = {c.key for c in todo}
    summary.stopped_before = sum(
        store.status(c) == "stopped" for c in every if c.key not in pending
    )
    progress = progress or Progress(summary, stream=stream)
    progress.summary = summary
    start = time.perf_counter()

    def record(cell: Cell, result: dict[str, Any]) -> None:
        row = store.append(cell, result)
        status = row["status"]
        summary.ok += status == "ok"
        summary.stopped += status == "stopped"
        summary.failed += status in ("error", "killed")
        summary.cell_seconds += float(row.get("seconds") or 0.0)
        progress.update()
        if on_result is not None:
            on_result(row)

    try:
        with _term_as_interrupt():
            summary.lost = _run_cells(
                todo,
                sweep,
                limits=limits,
                record=record,
                workers=workers,
                scheduler=scheduler,
                client=client,
            )
    except KeyboardInterrupt:
        interrupted()  # further Ctrl-C are ignored while the partial report is written
        summary.interrupted = True
        raise
    except SweepError:
        store.discard()  # no scheduler answered: nothing ran, nothing is left behind
        raise
    finally:
        store.close()
        summary.wall = time.perf_counter() - start
        if summary.finished or summary.interrupted or not todo:
            progress.update(final=True)
    return summary


def _run_cells(
    todo: list[Cell],
    sweep: Sweep,
    *,
    limits: str,
    record: Callable[[Cell, dict[str, Any]], None],
    workers: int,
    scheduler: str | None,
    client: Any,
) -> int:
    """Run ``todo``; the number of cells lost with the scheduler."""
    if todo and workers == 0 and client is None and scheduler is None:
        for cell in todo:
            record(cell, _serial(sweep, cell, limits))
    elif todo:
        with _client(client, scheduler, workers) as dask_client:
            return _distributed(dask_client, sweep, todo, limits, record)
    return 0


@contextmanager
def _term_as_interrupt() -> Iterator[None]:
    """SIGTERM (a batch system's preemption, ``kill``) stops a sweep as Ctrl-C does: the
    finished cells stay in the file and the cluster is closed."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum: int, frame: object) -> None:
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _serial(sweep: Sweep, cell: Cell, limits: str) -> dict[str, Any]:
    lim = sweep.limits
    return run_cell(
        sweep.study.name,
        cell.config,
        lim.max_seconds,
        lim.max_memory,
        limits,
        max_cpu_seconds=lim.max_cpu_seconds,
    )


def _distributed(
    client: Any,
    sweep: Sweep,
    todo: list[Cell],
    limits: str,
    record: Callable[[Cell, dict[str, Any]], None],
) -> int:
    """Run ``todo`` on ``client``'s cluster, a window of cells at a time; the number of cells
    not run because the scheduler went away (in flight and cancelled, or never sent: not
    written, so a re-run does them)."""
    dist = _distributed_module()
    lim = sweep.limits
    queue = iter(enumerate(todo))
    futures: dict[Any, Cell] = {}
    # with_results: results are fetched on the client's loop as tasks finish (not a round
    # trip each here); a window of cells in flight keeps the scheduler's queue short, so a
    # sweep of thousands of cells does not flood it on a busy machine
    pending = dist.as_completed([], with_results=True, raise_errors=False)

    def submit(count: int) -> None:
        if _gone(client):  # the scheduler went away: what is left is not run
            return
        for i, cell in itertools.islice(queue, count):
            try:
                future = client.submit(
                    run_cell,
                    sweep.study.name,
                    cell.config,
                    lim.max_seconds,
                    lim.max_memory,
                    limits,
                    max_cpu_seconds=lim.max_cpu_seconds,
                    pure=False,
                    key=f"{sweep.study.name}-{i}-{time.time_ns()}",
                )
            except dist.client.ClosedClientError:  # it closed between the check and now
                return
            futures[future] = cell
            pending.add(future)

    window = _window(client)
    submit(window)
    written = done = 0
    try:
        for future, value in _as_they_finish(pending, client):
            cell = futures.pop(future)
            future.release()
            done += 1
            if done % 100 == 0:
                window = _window(client)  # workers may have joined or left
            submit(window - len(futures))
            if isinstance(value, dict) and "status" in value:
                record(cell, value)
                written += 1
            elif not _cancelled(value, dist):
                record(cell, _failure(value))
                written += 1
    finally:
        if futures and not _gone(client):
            with contextlib.suppress(Exception):  # the scheduler may go while we cancel
                client.cancel(list(futures))
    return len(todo) - written


def _as_they_finish(pending: Any, client: Any) -> Iterator[tuple[Any, Any]]:
    """``(future, result)`` from ``pending`` (a ``distributed.as_completed``) as tasks finish,
    until none is left in flight or the client has lost its scheduler for good.

    A client whose scheduler goes away tries to reconnect (for its ``timeout``), then closes,
    and the tasks it had in flight never finish: iterating ``as_completed`` itself would wait
    for ever, so the client's status is checked between waits."""
    condition = getattr(pending, "thread_condition", None)
    while not pending.is_empty():
        if pending.has_ready():
            yield next(pending)
            continue
        if _gone(client):
            return
        if condition is None:
            time.sleep(0.05)
        else:
            with condition:
                condition.wait(timeout=0.1)


def _gone(client: Any) -> bool:
    """Whether ``client`` has closed (after its scheduler went away and did not come back)."""
    return getattr(client, "status", "running") in ("closing", "closed")


def _window(client: Any) -> int:
    """Cells kept in flight: two per worker thread, and a few more."""
    try:
        threads = sum(client.nthreads().values())
    except Exception:  # a scheduler that went away: the loop will say so
        threads = 1
    return 2 * max(1, threads) + 4


def _cancelled(value: Any, dist: Any) -> bool:
    err = value[1] if isinstance(value, tuple) and len(value) == 3 else value
    return isinstance(err, asyncio.CancelledError | concurrent.futures.CancelledError)


def _failure(value: Any) -> dict[str, Any]:
    killed = _distributed_module().KilledWorker
    err = value[1] if isinstance(value, tuple) and len(value) == 3 else value
    if isinstance(err, killed):
        return {"status": "killed", "error": f"killed its worker every time it ran ({err})"}
    return {"status": "error", "error": f"{type(err).__name__}: {err}"}


@contextmanager
def _client(client: Any, scheduler: str | None, workers: int) -> Iterator[Any]:
    """A Dask client: the one given, one of the scheduler at ``scheduler``, or of a new
    ``LocalCluster`` of ``workers`` processes (closed at the end)."""
    if client is not None:
        yield client
        return
    if scheduler is not None:
        try:
            remote = _distributed_module().Client(scheduler, timeout=SCHEDULER_TIMEOUT)
        except (OSError, TimeoutError, ValueError) as err:
            raise SweepError(f"--scheduler {scheduler}: no scheduler answers ({err})") from None
        try:
            yield remote
        finally:
            remote.close()
        return
    with local_cluster(workers) as local:
        yield local


@contextmanager
def local_cluster(workers: int) -> Iterator[Any]:
    """A client of a new ``LocalCluster``: ``workers`` processes of one thread each, on
    loopback, no dashboard, quiet logs, started with SIGINT ignored; closed at the end."""
    dist = _distributed_module()
    with _workers_ignore_sigint():
        cluster = dist.LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=":0",
            silence_logs=logging.ERROR,
        )
    local = dist.Client(cluster)
    try:
        yield local
    finally:
        _quiet_close(local, cluster)


SCHEDULER_TIMEOUT = 10.0
"""Seconds a client of ``--scheduler`` waits for it to answer, at the start and again when the
connection drops (reconnecting); then the cells in flight are counted lost (not written)."""

TIMEOUTS = {"distributed.comm.timeouts.connect": "60s", "distributed.comm.timeouts.tcp": "120s"}
"""Dask's comm timeouts, doubled and more: a worker or a scheduler starved of CPU by other work
on a shared machine is slow, not gone."""


def _distributed_module() -> Any:
    """``distributed``, imported when a sweep first needs it (untyped: held as Any), with the
    comm timeouts of `TIMEOUTS`."""
    dask: Any = importlib.import_module("dask")
    dask.config.set(TIMEOUTS)
    return importlib.import_module("distributed")


def _quiet_close(client: Any, cluster: Any) -> None:
    for thing in (client, cluster):
        try:
            thing.close()
        except Exception:  # closing after a Ctrl-C may find the loop already gone
            logging.getLogger("sweep").debug("closing %s failed", thing, exc_info=True)


@contextmanager
def _workers_ignore_sigint() -> Iterator[None]:
    """Start the worker processes with SIGINT ignored (they inherit it): Ctrl-C at the terminal
    reaches the whole process group, and only this process should answer it."""
    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    try:
        yield
    finally:
        if main:
            signal.signal(signal.SIGINT, previous)
