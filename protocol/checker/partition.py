"""One worker of the parallel search (`protocol.checker.parallel`): the states it owns.

A worker is a forked process that owns the states whose key hashes to it (`owners`), in its
own `protocol.checker.store.FlatStore`, and runs the levels its coordinator asks for: expand
its frontier with ``next_keys``, bucket the next keys by owner, swap the buckets with every
other worker (`protocol.checker.exchange`), keep what is new (as many as the coordinator
allows), and evaluate the safety properties on it. State ids across workers are global:
``local * workers + owner``, the parents stored with each state, so a trace is a chain of them.

Interned tables. A `protocol.system.System` key holds indices into interned tables (local
states, messages, channel contents) that grow as the search meets new values, so two
processes interning on their own would number one value differently and their keys would
not mean the same state. A worker's tables are swapped for `SharedTable`, which asks the
coordinator (the one numbering) for every value it does not know yet and learns every
value numbered since it last asked; the coordinator also sends what is new before a worker
reads keys other workers made. Keys mean one thing everywhere, the hash that partitions
them is the same everywhere, and the coordinator decodes any of them for traces.
"""

from __future__ import annotations

import os
import pickle
import resource
import signal
import struct
import time
from collections.abc import Callable, Sequence
from multiprocessing.connection import Connection
from typing import Any

import numpy as np
import numpy.typing as npt

from protocol.checker.exchange import PipeExchange, ShmExchange
from protocol.checker.frontier_tables import TableLimitError, distinct_rows
from protocol.checker.model import OVERFLOW, Key, Model
from protocol.checker.partition_numpy import Rows
from protocol.checker.properties import Kind, Property
from protocol.checker.store import FlatStore, _row_hashes, _row_weights
from protocol.checker.symmetry import Symmetry, SymmetryError
from protocol.interning import Table

__all__ = ["PHASES", "TABLES", "SharedTable", "Worker", "owners"]

CHUNK = 2048
"""States expanded between two looks at the stop flag."""

SYMMETRY_CHECKS = 2000
"""As `protocol.checker.bfs.SYMMETRY_CHECKS`, per worker (then 1 state in 97)."""

TABLES = ("states", "messages", "contents")
"""The interned tables of a `protocol.interning.LocalSteps` that keys index."""

PHASES = ("expand", "bucket", "swap", "merge", "wait", "label")
"""Where a worker's wall time goes, level after level: expanding its frontier, bucketing
the next keys, swapping buckets (waiting for the slowest peer included), deduplicating and
storing, waiting for the coordinator's grant (for every other worker), evaluating
properties."""

_HEAD = struct.Struct("<qq")  # keys in the bucket, the parent of an overflow (-1: none)

Sync = dict[str, list[Any]]
"""Values numbered since a worker last heard, table by table (in number order)."""


def owners(blob: bytes, width: int, workers: int) -> npt.NDArray[np.int64]:
    """The worker owning each key of ``blob`` (keys of ``width`` bytes end to end): the top of
    `protocol.checker.store.row_hash`, ``row_hash * workers >> 32``. Not ``row_hash %
    workers``: a store's table takes its home slots from the low bits of the same hash, and
    keys sharing their low bits would fill one slot in ``workers``."""
    if not blob:
        return np.zeros(0, dtype=np.int64)
    rows = np.frombuffer(blob, dtype=np.uint8).reshape(-1, width)
    return (_row_hashes(rows, _row_weights(width)) * workers) >> 32


class SharedTable(Table):
    """A `Table` whose numbers come from the coordinator: a value not known here is asked
    for (`Worker.ask`), so every process numbers every value alike."""

    __slots__ = ()

    def id(self, value: Any) -> int:
        found = self.ids.get(value)
        if found is None:
            if not _ASK:
                raise RuntimeError("a shared table outside a worker")
            found = _ASK[0](self, value)
        return found


_ASK: list[Callable[[Table, Any], int]] = []
"""The worker's `Worker.ask` (set after the fork: one worker a process)."""


def learn(table: Table, values: Sequence[Any]) -> None:
    """Append values the coordinator numbered (the next numbers of ``table``)."""
    for value in values:
        table.ids[value] = len(table.values)
        table.values.append(value)


class Worker:
    """The search of one worker, driven by messages from the coordinator on ``ctl``."""

    def __init__(
        self,
        me: int,
        *,
        workers: int,
        model: Model,
        props: tuple[Property, ...],
        symmetry: Symmetry | None,
        ctl: Connection,
        exchange: PipeExchange | ShmExchange,
        stop: Any,
    ) -> None:
        self.me, self.k, self.model, self.symmetry = me, workers, model, symmetry
        self.ctl, self.exchange, self.stop = ctl, exchange, stop
        self.store = FlatStore()
        self.safety = [p for p in props if p.kind in (Kind.ALWAYS, Kind.SOMETIMES)]
        self.deadlocks = [p for p in props if p.kind is Kind.DEADLOCK]
        self.all_props = props
        self.width = 0
        self.frontier = (0, 0)
        self.next_keys: Callable[[Key], list[Key] | None] = model.next_keys  # type: ignore[attr-defined]
        self.canon: Callable[[Key], Key] | None = symmetry.canonical if symmetry else None
        self.tables: dict[int, str] = {}
        self.home = os.getppid()
        self.times = dict.fromkeys(PHASES, 0.0)  # wall seconds
        self.rows: Rows | None = None  # the numpy core's successors (`use_numpy`)
        self.fallback = False
        self.cpu = dict.fromkeys(PHASES, 0.0)  # CPU seconds of this process
        self.by_name: dict[str, Table] = {}

    # -- interned tables -------------------------------------------------------------------
    def share(self, tables: dict[str, Table]) -> None:
        """Number values through the coordinator from now on (``tables``: the model's)."""
        for name, table in tables.items():
            table.__class__ = SharedTable
            self.tables[id(table)] = name
        self.by_name = tables
        _ASK[:] = [self.ask]

    def ask(self, table: Table, value: Any) -> int:
        self.ctl.send(("intern", self.tables[id(table)], value))
        number, sync = self.ctl.recv()
        self.learn(sync)
        return int(number)

    def learn(self, sync: Sync) -> None:
        for name, values in sync.items():
            learn(self.by_name[name], values)

    def use_numpy(self, *, fallback: bool = False) -> None:
        """Expand with the numpy core (after `share`: its tables intern shared values);
        ``fallback`` (core auto): state by state once a look-up table cannot grow."""
        self.rows = Rows(self.model, self.store, self.symmetry)
        self.fallback = fallback

    # -- the loop --------------------------------------------------------------------------
    def serve(self) -> None:
        """Answer the coordinator until it says ``quit`` (errors go back to it)."""
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the coordinator's
        try:
            self._start()
            while True:
                msg = self.ctl.recv()
                if msg[0] == "expand":
                    self.learn(msg[1])
                    decided = set(msg[2])
                    self.safety = [p for p in self.safety if p.name not in decided]
                    self.deadlocks = [p for p in self.deadlocks if p.name not in decided]
                    self._level()
                elif msg[0] == "path":
                    self.ctl.send([self._state(local) for local in msg[1]])
                else:
                    self.ctl.send(("times", self.times, self.cpu))
                    return
        except EOFError:  # the coordinator is gone
            return
        except BaseException as err:
            try:
                pickle.loads(pickle.dumps(err))  # the coordinator must rebuild it, not only
                self.ctl.send(("error", err))  # read it (a constructor of two arguments)
            except Exception:
                self.ctl.send(("error", RuntimeError(f"{type(err).__name__}: {err}")))

    def _state(self, local: int) -> tuple[Key, int]:
        return self.store.key(local), self.store.parent[local]

    def _start(self) -> None:
        keys = [k for _, k in self.model.initial()]
        if self.canon is not None:
            keys = [self.canon(k) for k in keys]
        width = {len(k) for k in keys if isinstance(k, bytes)}
        if len(width) != 1 or not all(isinstance(k, bytes) for k in keys):
            raise ValueError("initial keys are not bytes of one width")
        self.width = width.pop()
        mine = owners(b"".join(keys), self.width, self.k)  # type: ignore[arg-type]
        for key, owner in zip(keys, mine.tolist(), strict=True):
            if owner == self.me:
                self.store.add(key, -1)
        if not len(self.store):  # none of its own: fix the store's width now, or an
            self.store.add(bytes(self.width), -1)  # OVERFLOW met first would make it a
            self.store.truncate(0)  # store of records (pickled keys, no rows)
        self._report_stored(0, len(self.store), 0, aborted=False, stuck=[])

    def _report_stored(
        self, first: int, new: int, transitions: int, *, aborted: bool, stuck: list[Any]
    ) -> None:
        """Say how many states are new; keep as many as the coordinator allows, then say
        what the kept ones violate."""
        self.ctl.send(("stored", new, transitions, aborted, stuck, _rss()))
        at = _now()
        keep, sync = self.ctl.recv()
        self.learn(sync)
        self.store.truncate(first + keep)
        at = self._spent("wait", at)
        found = self._label(first, first + keep)
        self._spent("label", at)
        self.frontier = (first, first + keep)
        self.ctl.send(("level", keep, found, self.store.stored_bytes(), _rss(), _cpu()))

    def _label(self, start: int, stop: int) -> list[tuple[str, int]]:
        """The first state of ``start .. stop - 1`` that decides each pending property (as
        global ids), a channel overflow too."""
        if self.rows is not None:
            return self._label_rows(start, stop)
        found: list[tuple[str, int]] = []
        view, k, me, sym = self.model.view, self.k, self.me, self.symmetry
        pending = list(self.safety)
        for s, key in enumerate(self.store.keys_between(start, stop), start):
            if key == OVERFLOW:
                found.append(("channel capacity", s * k + me))
                continue
            v = view(key)
            if sym is not None and (s < SYMMETRY_CHECKS or s % 97 == 0):
                self._check_symmetric(key, v)
            for p in pending:
                if bool(p.predicate(v)) != (p.kind is Kind.ALWAYS):
                    found.append((p.name, s * k + me))
                    pending = [q for q in pending if q is not p]
        self.safety = [p for p in self.safety if p in pending]
        return found

    def _label_rows(self, start: int, stop: int) -> list[tuple[str, int]]:
        """`_label` with the numpy core's values of each property on the states' rows."""
        assert self.rows is not None
        found: list[tuple[str, int]] = []
        k, me, store = self.k, self.me, self.store
        over = store.get(OVERFLOW)
        if over is not None and start <= over < stop:
            found.append(("channel capacity", over * k + me))
        if self.symmetry is not None:
            for s in range(start, stop):
                if s != over and (s < SYMMETRY_CHECKS or s % 97 == 0):
                    key = store.key(s)
                    self._check_symmetric(key, self.model.view(key))
        for p in list(self.safety):
            if over is not None and start <= over < stop:  # its row is no state's: skipped
                neutral = np.array([p.kind is Kind.ALWAYS])
                before, after = (
                    self.rows.values(p, start, over),
                    self.rows.values(p, over + 1, stop),
                )
                holds = np.concatenate([before, neutral, after])
            else:
                holds = self.rows.values(p, start, stop)
            hit = np.flatnonzero(holds != (p.kind is Kind.ALWAYS))
            if hit.size:
                found.append((p.name, (start + int(hit[0])) * k + me))
                self.safety = [q for q in self.safety if q is not p]
        return found

    def _check_symmetric(self, key: Key, view: Any) -> None:
        assert self.symmetry is not None
        for g in range(1, self.symmetry.order):
            other = self.model.view(self.symmetry.apply(key, g))
            for p in self.all_props:
                if p(view) != p(other):
                    raise SymmetryError(
                        f"property {p.name!r} tells apart two states that differ only by the "
                        f"automorphism {list(self.symmetry.perms[g])}: "
                        "symmetry reduction would be unsound"
                    )

    # -- one level -------------------------------------------------------------------------
    def _stopped(self) -> bool:
        """Whether to give the level up (and exit when the coordinator is gone)."""
        if os.getppid() != self.home:
            os._exit(1)
        return bool(self.stop.value)

    def _level(self) -> None:
        at = _now()
        lo, hi = self.frontier
        k, me = self.k, self.me
        level = None
        if self.rows is not None:
            try:
                level = self.rows.expand(lo, hi, k=k, me=me, stop=self._stopped)
            except TableLimitError:  # raised before anything was stored
                if not self.fallback:
                    raise
                self.rows = None  # core auto: state by state from here on
        if level is not None:
            stuck: list[tuple[str, int]] = []
            for s in level.stuck:
                stuck += self._deadlocked(self.store.key(s), s * k + me, stuck)
            transitions, aborted = level.transitions, level.aborted
            blob, parents, overflow = level.blob, level.parents, level.overflow
        else:
            blob, parents, overflow, transitions, aborted, stuck = self._expand(lo, hi)
        at = self._spent("expand", at)
        out = self._buckets(blob, parents, overflow)
        at = self._spent("bucket", at)
        got = self.exchange.swap({j: b for j, b in out.items() if j != me})
        got[me] = out[me]
        at = self._spent("swap", at)
        before = len(self.store)
        new = self._merge([got[j] for j in range(k)])
        self._spent("merge", at)
        self._report_stored(before, new, transitions, aborted=aborted, stuck=stuck)

    def _expand(
        self, lo: int, hi: int
    ) -> tuple[bytes, npt.NDArray[np.int64], int, int, bool, list[tuple[str, int]]]:
        """States ``lo .. hi - 1`` expanded one by one: their distinct next keys end to end,
        a parent of each, a parent of the overflow (or -1), the transitions, whether the stop
        flag cut it short, and the deadlocks found."""
        first: dict[Key, int] = {}  # next key -> a parent (global id), each key once
        transitions, aborted = 0, False
        stuck: list[tuple[str, int]] = []
        k, me, canon, next_keys = self.k, self.me, self.canon, self.next_keys
        for start in range(lo, hi, CHUNK):
            if self._stopped():
                aborted = True
                break
            keys = self.store.keys_between(start, min(hi, start + CHUNK))
            for s, key in enumerate(keys, start):
                if key == OVERFLOW:
                    continue
                nexts = next_keys(key)
                if nexts is None:  # every branch of every action, as the serial search
                    nexts = [raw for _, bs in self.model.successors(key) for _, raw in bs]
                if not nexts:
                    stuck += self._deadlocked(key, s * k + me, stuck)
                    continue
                transitions += len(nexts)
                first.update(dict.fromkeys(map(canon, nexts) if canon else nexts, s * k + me))
        overflow = first.pop(OVERFLOW, -1)
        keys = list(first)
        blob = b"".join(keys)  # type: ignore[arg-type]
        if len(blob) != len(keys) * self.width:
            raise ValueError(f"next keys are not all bytes of width {self.width}")
        parents = np.fromiter(first.values(), np.int64, len(keys))
        return blob, parents, overflow, transitions, aborted, stuck

    def _spent(self, phase: str, since: tuple[float, float]) -> tuple[float, float]:
        """Count the wall and CPU time since ``since`` to ``phase``; now."""
        now = _now()
        self.times[phase] += now[0] - since[0]
        self.cpu[phase] += now[1] - since[1]
        return now

    def _deadlocked(self, key: Key, gid: int, found: list[tuple[str, int]]) -> list[Any]:
        """The deadlock properties a state with no next key violates (not yet reported)."""
        done = {name for name, _ in found}
        view = self.model.view(key)
        return [(p.name, gid) for p in self.deadlocks if p.name not in done and not p(view)]

    def _buckets(
        self, blob: bytes, parents: npt.NDArray[np.int64], overflow: int
    ) -> dict[int, bytes]:
        """The next keys (end to end) and their parents, worker by worker, as bytes
        (`_HEAD`, keys, int64 parents); an overflow goes to worker 0."""
        n, w = parents.size, self.width
        owner = owners(blob, w, self.k)
        order = np.argsort(owner, kind="stable")
        rows = np.frombuffer(blob, dtype=np.uint8).reshape(n, w)[order]
        parents = parents[order]
        bounds = np.searchsorted(owner[order], np.arange(self.k + 1))
        out: dict[int, bytes] = {}
        for j in range(self.k):
            a, b = int(bounds[j]), int(bounds[j + 1])
            head = _HEAD.pack(b - a, overflow if j == 0 else -1)
            out[j] = head + rows[a:b].tobytes() + parents[a:b].tobytes()
        return out

    def _merge(self, buckets: list[bytes]) -> int:
        """Store the keys of ``buckets`` not stored yet (the first parent of each); how many."""
        parts: list[bytes] = []
        parents: list[npt.NDArray[np.int64]] = []
        overflow, w = -1, self.width
        for blob in buckets:
            n, over = _HEAD.unpack_from(blob)
            if over >= 0 and overflow < 0:
                overflow = over
            end = _HEAD.size + n * w
            parts.append(blob[_HEAD.size : end])
            parents.append(np.frombuffer(blob, dtype=np.int64, count=n, offset=end))
        store = self.store
        rows = np.frombuffer(b"".join(parts), dtype=np.uint8).reshape(-1, w)
        every = np.concatenate(parents)
        if store.width == w:  # the keys as rows: no bytes object per key
            found = store.find_rows(rows)
        else:  # nothing stored yet
            found = store.find_many([row.tobytes() for row in rows])
        missing = np.flatnonzero(found < 0)
        if missing.size:  # two workers may send one key: its first occurrence
            firsts, _ = distinct_rows(rows[missing], groups=False)
            missing = missing[firsts]
        limit = (2**31 - 2) // self.k
        if len(store) + missing.size + 1 > limit:
            raise OverflowError(f"a worker of {self.k} holds at most {limit:,} states")
        start = len(store)
        new = np.ascontiguousarray(rows[missing])
        if store.width == w:
            store.extend_rows(new, every[missing].tolist())
        else:
            store.extend([row.tobytes() for row in new], every[missing].tolist())
        if overflow >= 0 and store.get(OVERFLOW) is None:
            store.add(OVERFLOW, overflow)
        return len(store) - start


def _now() -> tuple[float, float]:
    return time.perf_counter(), time.process_time()


def _rss() -> float:
    """Peak resident memory of this process, MB."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _cpu() -> float:
    return time.process_time()
