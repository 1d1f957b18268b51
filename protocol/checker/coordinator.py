"""The coordinator of the parallel search (`protocol.checker.parallel`): its workers, their
pipes, and the level loop.

`Coordinator` forks the workers (`protocol.checker.partition.Worker`), numbers interned
values for them, grants room under ``max_states``, watches the clock, the memory and the
workers' sentinels while a level runs, and rebuilds each counterexample from its chain of
global ids by replaying it on the model.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import resource
import signal
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction
from glob import glob
from multiprocessing.connection import Connection, wait
from multiprocessing.process import BaseProcess
from types import FrameType
from typing import Any, NoReturn

from protocol.checker.bfs import Bounds, Discovery
from protocol.checker.exchange import PipeExchange, ShmExchange
from protocol.checker.model import Key, Model
from protocol.checker.partition import PHASES, TABLES, Worker
from protocol.checker.properties import Kind, Property
from protocol.checker.symmetry import Symmetry
from protocol.checker.trace import Step, Trace, replay
from protocol.guard import Interrupted, current, interrupted, poll
from protocol.interning import LocalSteps, Table

__all__ = ["WAIT", "Coordinator", "ParallelRun", "WorkerDiedError", "WorkerError"]

WAIT = 0.05
"""Seconds between two looks at the clock and the workers' memory while a level runs."""


class WorkerError(RuntimeError):
    """A worker process died or failed; the search was stopped."""


class WorkerDiedError(WorkerError):
    """A worker process ended without a word (killed: most often for the machine's memory)."""


@dataclass
class ParallelRun:
    """What a parallel search found, with the costs of its levels."""

    states: int
    transitions: int
    depth: int
    seconds: float
    complete: bool
    stopped: str | None
    discoveries: dict[str, Discovery]
    workers: int
    peak_rss_mb: float
    """The workers' peak resident memory summed, plus this process's."""
    stored_bytes: int
    cpu_seconds: float
    """CPU time of the workers and this process during the search."""
    per_worker: list[int] = field(default_factory=list)
    """States each worker owns."""
    phases: dict[str, float] = field(default_factory=dict)
    """Wall seconds of the workers, summed, by `protocol.checker.partition.PHASES`."""
    phases_cpu: dict[str, float] = field(default_factory=dict)
    """CPU seconds of the workers, summed, by phase."""
    asked: int = 0
    """Values the workers asked this process to number (each a round trip)."""
    core: str = "python"
    """How the workers expanded their states: ``python`` or ``numpy``."""


class Coordinator:
    """The coordinator's side: the workers, their pipes, and the level loop."""

    def __init__(
        self,
        model: Model,
        props: tuple[Property, ...],
        *,
        workers: int,
        bounds: Bounds,
        symmetry: Symmetry | None,
        progress: Callable[[int, int], None] | None,
        transport: str,
        numpy: bool,
        fallback: bool = False,
    ) -> None:
        self.model, self.props, self.k, self.bounds = model, props, workers, bounds
        self.symmetry, self.progress, self.transport = symmetry, progress, transport
        self.numpy, self.fallback = numpy, fallback
        steps = getattr(model, "steps", None)
        self.tables: dict[str, Table] = (
            {name: getattr(steps, name) for name in TABLES} if isinstance(steps, LocalSteps) else {}
        )
        self.known = [dict.fromkeys(self.tables, 0) for _ in range(workers)]
        self.initial: dict[Key, Fraction] = {}
        self.found: dict[str, tuple[int, int]] = {}  # property -> (depth, global id)
        self.kinds = {p.name: p.kind for p in props}
        self.kinds["channel capacity"] = Kind.ALWAYS
        self.counts = [0] * workers
        self.rss = [0.0] * workers
        self.sizes = [0] * workers
        self.stopped: str | None = None
        self.asked = 0  # values the workers asked for
        self.prefix = f"rt{os.getpid()}_"
        guard = current()
        limits = [bounds.max_memory_mb, guard.max_memory_mb if guard else None]
        self.max_memory = min((m for m in limits if m is not None), default=None)
        ctx = multiprocessing.get_context("fork")
        self.flag = ctx.RawValue("b", 0)
        self.ctx = ctx

    # -- workers ---------------------------------------------------------------------------
    def _start(self) -> None:
        ctx, k = self.ctx, self.k
        # Every worker starts with the tables as they are now (numbered before the fork).
        self.known = [{n: len(t.values) for n, t in self.tables.items()} for _ in range(k)]
        ends = [ctx.Pipe() for _ in range(k)]
        pairs = {(i, j): ctx.Pipe() for i in range(k) for j in range(i + 1, k)}
        self.ctl: list[Connection] = [mine for mine, _ in ends]
        self.procs: list[BaseProcess] = []
        for me in range(k):
            peers = {
                j: pairs[min(me, j), max(me, j)][0 if me < j else 1] for j in range(k) if j != me
            }
            ctl = ends[me][1]

            def body(
                me: int = me, ctl: Connection = ctl, peers: dict[int, Connection] = peers
            ) -> None:
                self._close_others(me, ends, pairs)
                exchange = (
                    PipeExchange(peers)
                    if self.transport == "pipe"
                    else ShmExchange(peers, self.prefix)
                )
                worker = Worker(
                    me,
                    workers=k,
                    model=self.model,
                    props=self.props,
                    symmetry=self.symmetry,
                    ctl=ctl,
                    exchange=exchange,
                    stop=self.flag,
                )
                if self.tables:
                    worker.share(self.tables)
                if self.numpy:
                    worker.use_numpy(fallback=self.fallback)
                worker.serve()

            proc = ctx.Process(target=body, name=f"rolltrack-worker-{me}", daemon=True)
            proc.start()
            self.procs.append(proc)
        for _, theirs in ends:
            theirs.close()
        for a, b in pairs.values():
            a.close()
            b.close()

    @staticmethod
    def _close_others(
        me: int,
        ends: list[tuple[Connection, Connection]],
        pairs: dict[tuple[int, int], tuple[Connection, Connection]],
    ) -> None:
        """In worker ``me``: close every pipe end that is not its own (so a peer's death is
        an end of file, not a wait for ever)."""
        for i, (coordinator, worker) in enumerate(ends):
            coordinator.close()
            if i != me:
                worker.close()
        for (i, j), (a, b) in pairs.items():
            if i != me:
                a.close()
            if j != me:
                b.close()

    def _stop_workers(self) -> None:
        for proc in self.procs:
            if proc.is_alive():
                proc.kill()
        for proc in self.procs:
            proc.join(5)
        for conn in self.ctl:
            conn.close()
        for name in glob(f"/dev/shm/{self.prefix}*"):
            with contextlib.suppress(OSError):
                os.unlink(name)

    # -- messages --------------------------------------------------------------------------
    def _sync(self, w: int) -> dict[str, list[Any]]:
        """The values numbered since worker ``w`` last heard (and now it has)."""
        out: dict[str, list[Any]] = {}
        for name, table in self.tables.items():
            have = self.known[w][name]
            if have < len(table.values):
                out[name] = table.values[have:]
                self.known[w][name] = len(table.values)
        return out

    def _gather(self, kind: str) -> list[tuple[Any, ...]]:
        """One message of ``kind`` from every worker, numbering values for them meanwhile;
        every `WAIT` s the clock and the memory are looked at (a bound sets the stop flag)."""
        got: dict[int, tuple[Any, ...]] = {}
        by_conn = {conn: w for w, conn in enumerate(self.ctl)}
        by_sentinel = {proc.sentinel: w for w, proc in enumerate(self.procs)}
        while len(got) < self.k:
            try:  # a worker that has answered waits in silence (or exits, after "times")
                pending: list[Connection | int] = [c for c, w in by_conn.items() if w not in got]
                pending += [s for s, w in by_sentinel.items() if w not in got]
                ready = wait(pending, timeout=WAIT)
                for obj in ready:
                    if isinstance(obj, Connection):
                        self._receive(by_conn[obj], obj, kind, got)
                for obj in ready:
                    if isinstance(obj, int) and by_sentinel[obj] not in got:
                        self._died(by_sentinel[obj], kind)
                self._watch()
            except KeyboardInterrupt:  # not in the main thread: no handler of ours
                self._interrupt()
        return [got[w] for w in range(self.k)]

    def _interrupt(self) -> None:
        """Ctrl-C: every worker stops at its next look at the flag, the level is dropped,
        and the search ends with what it has (a second Ctrl-C stops it at once)."""
        if self.stopped == "interrupted":
            raise KeyboardInterrupt
        interrupted()
        self.stopped = "interrupted"
        self.flag.value = 1

    def _on_sigint(self, signum: int, frame: FrameType | None) -> None:
        self._interrupt()

    def _receive(
        self, w: int, conn: Connection, kind: str, got: dict[int, tuple[Any, ...]]
    ) -> None:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            self._died(w, kind)
        if msg[0] == "intern":
            self.asked += 1
            number = self.tables[msg[1]].id(msg[2])
            conn.send((number, self._sync(w)))
        elif msg[0] == "error":
            err = msg[1]
            if isinstance(err, Exception):
                raise err
            raise WorkerError(f"worker {w} of {self.k} failed: {err!r}")
        elif msg[0] == kind:
            got[w] = msg
        else:
            raise WorkerError(f"worker {w} sent {msg[0]!r} while {kind!r} was awaited")

    def _died(self, w: int, kind: str) -> NoReturn:
        proc = self.procs[w]
        proc.join(1)
        code = proc.exitcode
        how = (
            f"was killed by signal {-code}" if code is not None and code < 0 else f"exited ({code})"
        )
        raise WorkerDiedError(
            f"worker {w} of {self.k} (pid {proc.pid}) {how} while the search awaited "
            f"{kind!r} at depth {self.depth}; the search was stopped"
        )

    def _watch(self) -> None:
        """Set the stop flag when the time or the memory is up."""
        if self.flag.value:
            return
        limit = self.bounds.max_seconds
        if limit is not None and time.perf_counter() - self.started > limit:
            self.stopped, self.flag.value = "max_seconds", 1
        elif self.max_memory is not None and self._resident() > self.max_memory:
            self.stopped, self.flag.value = "max_memory", 1

    def _resident(self) -> float:
        """Resident memory of the workers and this process now, MB."""
        page = os.sysconf("SC_PAGE_SIZE") / 2**20
        total = 0.0
        for pid in [os.getpid(), *(p.pid for p in self.procs)]:
            try:
                with open(f"/proc/{pid}/statm") as f:
                    total += int(f.read().split()[1]) * page
            except (OSError, IndexError, ValueError):
                continue
        return total

    def _send_all(self, msg: Callable[[int], tuple[Any, ...]]) -> None:
        for w, conn in enumerate(self.ctl):
            conn.send(msg(w))

    # -- the search ------------------------------------------------------------------------
    def run(self) -> ParallelRun:
        self.depth = 0
        for p, key in self.model.initial():  # numbered here, before the fork: shared by all
            canon = self.symmetry.canonical(key) if self.symmetry else key
            self.initial.setdefault(canon, p)
        self.started = time.perf_counter()
        cpu = time.process_time(), resource.getrusage(resource.RUSAGE_CHILDREN)
        transitions = 0
        mine = threading.current_thread() is threading.main_thread()
        previous = signal.signal(signal.SIGINT, self._on_sigint) if mine else None
        try:
            self._start()
            self._store_level(first=True)
            while True:
                frontier = sum(self.fronts)
                if frontier == 0 or self.stopped is not None:
                    break
                reason = self._bound(frontier)
                if reason is not None:
                    self.stopped = reason
                    break
                self._send_all(lambda w: ("expand", self._sync(w), list(self.found)))
                transitions += self._store_level(first=False)
            discoveries = self._discoveries()
            self._send_all(lambda w: ("quit",))
            phases = dict.fromkeys(PHASES, 0.0)
            phases_cpu = dict.fromkeys(PHASES, 0.0)
            for msg in self._gather("times"):
                for name in PHASES:
                    phases[name] += msg[1][name]
                    phases_cpu[name] += msg[2][name]
            for proc in self.procs:
                proc.join(5)
        finally:
            if mine:
                signal.signal(
                    signal.SIGINT, signal.default_int_handler if previous is None else previous
                )
            self._stop_workers()
        children = resource.getrusage(resource.RUSAGE_CHILDREN)
        spent = time.process_time() - cpu[0]
        spent += children.ru_utime + children.ru_stime - cpu[1].ru_utime - cpu[1].ru_stime
        run = ParallelRun(
            states=sum(self.counts),
            transitions=transitions,
            depth=self.depth,
            seconds=time.perf_counter() - self.started,
            complete=self.stopped is None,
            stopped=self.stopped,
            discoveries=discoveries,
            workers=self.k,
            peak_rss_mb=sum(self.rss) + resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
            stored_bytes=sum(self.sizes),
            cpu_seconds=spent,
            per_worker=list(self.counts),
            phases=phases,
            phases_cpu=phases_cpu,
            asked=self.asked,
            core="numpy" if self.numpy else "python",
        )
        if self.stopped == "interrupted":
            raise Interrupted(run)
        return run

    def _bound(self, frontier: int) -> str | None:
        """The bound that stops the search before the next level, or None."""
        total = sum(self.counts)
        if self.bounds.max_depth is not None and self.depth >= self.bounds.max_depth:
            return "max_depth"
        if self.bounds.max_states is not None and total >= self.bounds.max_states:
            return "max_states"
        if self.progress is not None:
            self.progress(total - frontier, total)
        return poll(total - frontier, total, unit="states")

    def _store_level(self, *, first: bool) -> int:
        """Grant room to the new states of a level, then take what they decided; the
        transitions of the level (0 when it was stopped)."""
        stored = self._gather("stored")
        new = [msg[1] for msg in stored]
        aborted = self.flag.value == 1 and not first
        keep = [0] * self.k if aborted else self._room(new, first=first)
        self._send_all(lambda w: (keep[w], self._sync(w)))
        for msg in stored:
            for name, gid in msg[4]:  # deadlocks, found while expanding depth self.depth
                self._note(name, self.depth, gid)
        levels = self._gather("level")
        if sum(keep):
            self.depth += 0 if first else 1
        for w, msg in enumerate(levels):
            self.counts[w] += msg[1]
            self.sizes[w], self.rss[w] = msg[3], msg[4]
            for name, gid in msg[2]:
                self._note(name, self.depth, gid)
        self.fronts = keep
        return 0 if aborted else sum(msg[2] for msg in stored)

    def _room(self, new: list[int], *, first: bool) -> list[int]:
        """How many of its new states each worker keeps: all, unless ``max_states`` falls
        in this level (then in worker order, up to the bound; the initial states all)."""
        limit = self.bounds.max_states
        if first or limit is None:
            return new
        room = max(0, limit - sum(self.counts))
        keep = []
        for n in new:
            keep.append(min(n, room))
            room -= keep[-1]
        return keep

    def _note(self, name: str, depth: int, gid: int) -> None:
        if name not in self.found:
            self.found[name] = (depth, gid)

    # -- traces ----------------------------------------------------------------------------
    def _path(self, gid: int) -> list[Key]:
        """The keys from an initial state to global id ``gid``, asked of their owners."""
        keys: list[Key] = []
        while gid >= 0:
            owner, local = gid % self.k, gid // self.k
            self.ctl[owner].send(("path", [local]))
            ((key, gid),) = self._answer(owner)
            keys.append(key)
        return keys[::-1]

    def _answer(self, w: int) -> list[tuple[Key, int]]:
        conn = self.ctl[w]
        while not conn.poll(WAIT):
            if not self.procs[w].is_alive():
                self._died(w, "path")
        msg = conn.recv()
        if isinstance(msg, tuple) and msg and msg[0] == "error":
            raise msg[1]
        return msg  # type: ignore[no-any-return]

    def _trace(self, gid: int) -> Trace:
        keys = self._path(gid)
        prob = self.initial.get(keys[0], Fraction(1))
        steps = [Step(None, prob, keys[0])]
        steps += replay(self.model, keys[0], keys[1:], self.symmetry)
        return Trace(steps)

    def _discoveries(self) -> dict[str, Discovery]:
        """What was found, in the order found, each with its rebuilt trace."""
        out: dict[str, Discovery] = {}
        for name, (_, gid) in sorted(self.found.items(), key=lambda item: item[1][0]):
            kind = self.kinds[name]
            trace = self._trace(gid)
            if name == "channel capacity":
                detail = "a send found its channel full (raise the capacity or use drop-on-full)"
                out[name] = Discovery(name, kind, "violated", trace, detail)
            elif kind is Kind.SOMETIMES:
                out[name] = Discovery(name, kind, "witnessed", trace)
            elif kind is Kind.DEADLOCK:
                out[name] = Discovery(
                    name, kind, "violated", trace, "a reachable state has no successor"
                )
            else:
                out[name] = Discovery(name, kind, "violated", trace)
        return out
