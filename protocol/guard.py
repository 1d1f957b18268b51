"""Budgets, progress and interruption for long computations: one ambient guard they all poll.

A caller (the ``rolltrack`` command, a test, a notebook) opens `guarded` around its work; the
long loops underneath -- the checker's breadth-first search, the topology enumerator, the
simulator's physics loop -- call `poll` (stop cleanly, keep a partial result) or `checkpoint`
(raise `BudgetError`) every few thousand steps. Each call reports progress to the guard's
``report`` callback and checks its memory and time budgets. Outside `guarded` both are no-ops
costing one context-variable lookup, so the library behaves as before.

A Ctrl-C that lands in a loop able to keep a partial result becomes `Interrupted` (a
`KeyboardInterrupt`, so scripts still stop) carrying that result.

Examples
--------
>>> with guarded(Guard(max_seconds=0.0)) as guard:
...     poll(10, 100, unit="states")
'max_seconds'
>>> poll(10) is None  # no guard open
True
"""

from __future__ import annotations

import os
import resource
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = [
    "BudgetError",
    "Guard",
    "Interrupted",
    "address_space_limit_mb",
    "checkpoint",
    "current",
    "default_max_memory_mb",
    "guarded",
    "interrupted",
    "memory_mb",
    "poll",
]

Report = Callable[[str, float, float | None], None]
"""``report(unit, done, total)``: progress of the loop counting ``unit`` (total may be None)."""

MEMORY_EVERY = 0.1
"""Seconds between two readings of the process's memory (a read costs tens of microseconds)."""

_MB = 1024 * 1024


class BudgetError(Exception):
    """A budget ran out before the work finished (``reason``: max_memory, max_seconds or
    max_cpu_seconds)."""

    def __init__(self, reason: str, message: str) -> None:
        super().__init__(message)
        self.reason = reason


class Interrupted(KeyboardInterrupt):
    """Ctrl-C, carrying what was computed so far (``partial``: an exploration or a result)."""

    def __init__(self, partial: Any = None) -> None:
        super().__init__()
        self.partial = partial


def memory_mb() -> float:
    """The resident memory of this process now, MB (the peak where /proc is unavailable)."""
    try:
        resident = int(Path("/proc/self/statm").read_text().split()[1])
    except (OSError, IndexError, ValueError):
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return resident * os.sysconf("SC_PAGE_SIZE") / _MB


def _address_space_mb() -> float:
    try:
        size = int(Path("/proc/self/statm").read_text().split()[0])
    except (OSError, IndexError, ValueError):
        return 0.0
    return size * os.sysconf("SC_PAGE_SIZE") / _MB


def address_space_limit_mb() -> float | None:
    """The process's address-space limit (``ulimit -v``), MB, or None when unlimited."""
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    return None if soft == resource.RLIM_INFINITY else soft / _MB


def default_max_memory_mb() -> float:
    """The memory budget when none is given: 80% of the machine's memory or of the cgroup's
    limit, whichever is smaller (a container's limit is what kills a process first)."""
    try:
        total = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE") / _MB
    except (OSError, ValueError):
        total = 8192.0
    for name in ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"):
        try:
            text = Path(name).read_text().strip()
        except OSError:
            continue
        if text.isdigit():
            total = min(total, int(text) / _MB)
    return 0.8 * total


@dataclass
class Guard:
    """The budgets and the progress callback of one piece of work.

    ``max_memory_mb`` bounds the resident memory; an address-space limit (``ulimit -v``) is
    respected too, with a tenth of it kept free, since that is where a ``MemoryError`` comes
    from. ``max_seconds`` (wall clock) and ``max_cpu_seconds`` (this process's CPU time, all
    its threads: what the work costs whatever else the machine runs) count from the guard's
    creation.
    """

    max_memory_mb: float | None = None
    max_seconds: float | None = None
    max_cpu_seconds: float | None = None
    report: Report | None = None
    on_interrupt: Callable[[], None] | None = None
    """Called when a Ctrl-C is turned into a partial result (the command line ignores further
    Ctrl-C then, so the partial report gets printed)."""
    started: float = field(default_factory=time.perf_counter)
    cpu_started: float = field(default_factory=time.process_time)
    _address_mb: float | None = field(default_factory=address_space_limit_mb, repr=False)
    _read_at: float = field(default=-1.0, repr=False)
    _over: str | None = field(default=None, repr=False)

    def exceeded(self) -> str | None:
        """The budget that ran out (``"max_memory"``, ``"max_seconds"``,
        ``"max_cpu_seconds"``), or None."""
        now = time.perf_counter()
        if self.max_seconds is not None and now - self.started > self.max_seconds:
            return "max_seconds"
        cpu = self.max_cpu_seconds
        if cpu is not None and time.process_time() - self.cpu_started > cpu:
            return "max_cpu_seconds"
        if now - self._read_at >= MEMORY_EVERY:
            self._read_at = now
            address = self._address_mb
            over = self._over_resident() or (
                address is not None and _address_space_mb() > 0.9 * address
            )
            self._over = "max_memory" if over else None
        return self._over

    def describe(self, reason: str) -> str:
        """One line saying which budget ran out."""
        if reason == "max_seconds":
            return f"stopped after {self.max_seconds:g} s (the time budget)"
        if reason == "max_cpu_seconds":
            return f"stopped after {self.max_cpu_seconds:g} CPU s (the CPU time budget)"
        limit = self.max_memory_mb if self._over_resident() else self._address_limit()
        return f"stopped at {memory_mb():,.0f} MB resident (the memory budget is {limit:,.0f} MB)"

    def _over_resident(self) -> bool:
        return self.max_memory_mb is not None and memory_mb() > self.max_memory_mb

    def _address_limit(self) -> float:
        return 0.9 * (self._address_mb or 0.0)


_CURRENT: ContextVar[Guard | None] = ContextVar("rolltrack_guard", default=None)


def current() -> Guard | None:
    """The guard in force, if any."""
    return _CURRENT.get()


@contextmanager
def guarded(guard: Guard) -> Iterator[Guard]:
    """Put ``guard`` in force for the block (nested blocks replace it until they end)."""
    token = _CURRENT.set(guard)
    try:
        yield guard
    finally:
        _CURRENT.reset(token)


def interrupted() -> None:
    """Say that a Ctrl-C is being turned into a partial result (`Guard.on_interrupt`)."""
    guard = _CURRENT.get()
    if guard is not None and guard.on_interrupt is not None:
        guard.on_interrupt()


def poll(done: float, total: float | None = None, *, unit: str = "") -> str | None:
    """Report progress; return the budget that ran out (the caller stops and keeps what it
    has), or None to go on."""
    guard = _CURRENT.get()
    if guard is None:
        return None
    if guard.report is not None:
        guard.report(unit, done, total)
    return guard.exceeded()


def checkpoint(done: float, total: float | None = None, *, unit: str = "") -> None:
    """As `poll`, but raise `BudgetError` when a budget ran out (for loops with nothing
    partial worth keeping)."""
    reason = poll(done, total, unit=unit)
    if reason is not None:
        guard = _CURRENT.get()
        assert guard is not None
        raise BudgetError(reason, guard.describe(reason))
