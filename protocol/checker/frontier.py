"""The numpy core: a breadth-first level expanded as arrays, for plain `System` models.

`protocol.checker.bfs.explore` expands states in runs of the BFS queue (never across a
level). With ``core="numpy"`` a run is not expanded state by state in Python: its keys, read
straight from the `protocol.checker.store.FlatStore`'s bytes, are a 2-D array (states x
slots of the `protocol.wiring.Layout`), and every action kind is applied to the whole run at
once:

- a FIFO delivery on channel ``ch``: gather the channel's contents id, look its head and
  rest up (the system's pop memo, as a table), look the receiver's step up by (local state,
  port, message), scatter the rest, the new local state and each send appended to its
  channel (the push memo, as a table; ``-1`` is an overflow, the key `OVERFLOW`);
- a module's tick likewise, by (local state).

A step with several outcomes gives several rows (each action's equal keys merged, first
kept, as `protocol.stepwise.Stepwise.next_keys` does). Every table is filled from the
system's own memoised Python code (`protocol.checker.frontier_tables`): the automaton is
never re-implemented, a missing entry is computed by the system once and looked up after.
The rows of a run are laid out in the order the Python path generates them (state, then
action, then outcome); the distinct ones are found with one sort (each row packed into as
few 64-bit words as its values need), looked up in the store in one batch
(`FlatStore.find_rows`) and the new ones added in the order of their first occurrence, so
states get the ids, parents and labels of the Python core, and a ``max_states`` bound stops
before the same state. Under a `protocol.checker.symmetry.Symmetry` each row is replaced by
its smallest permuted vector, the permutations applied as column permutations
(`protocol.checker.frontier_tables.Orbits`). Safety properties are decided a batch of new
states at a time (`protocol.checker.frontier_labels`; the explorer records the discoveries,
labels and symmetry checks, `protocol.checker.bfs`), as the Python path decides them.

What it supports (`refusal` says why not, naming the field): a `System` whose successors are
`System`'s own (no subclass changes them, no abstraction map), FIFO channels without loss or
duplication (any capacity, either overflow), untimed, modules started together or one at a
time, a quiet environment (so links never change), no sensed reading, the flat store, no
partial-order reduction, and no edges (liveness needs them). Anything else runs on the
Python core, chosen automatically by ``core="auto"``; ``core="numpy"`` refuses it in one
line.
"""

from __future__ import annotations

from bisect import bisect_right
from collections.abc import Callable
from fractions import Fraction
from typing import Any

import numpy as np
import numpy.typing as npt

from protocol.checker.frontier_labels import Bools, Values
from protocol.checker.frontier_tables import Ints, LazyTable, Orbits, Outcomes, distinct_rows
from protocol.checker.model import OVERFLOW, Key
from protocol.checker.properties import Property
from protocol.checker.store import FlatStore
from protocol.checker.symmetry import Symmetry
from protocol.interning import StepOut
from protocol.network import Order, Startup
from protocol.slots import CRASHED_ID, EMPTY, NOT_STARTED_ID, RECEIVE, START, TICK
from protocol.view import View
from protocol.wiring import StateLimitError

__all__ = ["CHUNK", "CORES", "CoreError", "Frontier", "refusal"]

CORES = ("auto", "python", "numpy")
"""The cores `protocol.checker.bfs.explore` takes: ``numpy`` (this module, refusing what it
does not support), ``python`` (a state at a time) and ``auto`` (numpy when supported)."""

CHUNK = 8192
"""States of a level expanded together (the Python core's runs are 2,048 states)."""

_ORDINAL = 16
"""Bits of an outcome's number in a candidate's sort ordinal (state, action, outcome)."""


class CoreError(ValueError):
    """A core that cannot explore the model or the options asked for (the reason names the
    field)."""


def refusal(
    model: Any,
    *,
    store: str,
    symmetry: bool,
    reduction: bool,
    edges: bool,
    fast: bool,
) -> str | None:
    """Why the numpy core cannot explore ``model`` with these options (one line naming the
    field), or None when it can."""
    from protocol.stepwise import Stepwise
    from protocol.system import System

    no = "`core` numpy"
    if store != "flat":
        return f"{no} needs `store` flat, got {store!r}"
    if reduction:
        return f"{no} takes no `reduction` (its proviso asks for one state at a time)"
    if edges:
        return f"{no} keeps no edges, which liveness properties need (`core` python or auto)"
    if not fast:
        return f"{no} is a safety fast path: it takes no full path (fast=False)"
    if not isinstance(model, System):
        return f"{no} explores a protocol.system.System, not a {type(model).__name__}"
    kind = type(model)
    if (
        not model.has_plain_successors()
        or kind.next_keys is not Stepwise.next_keys
        or kind.keys_by_action is not Stepwise.keys_by_action
    ):
        return f"{no} explores System's own successors; {kind.__name__} changes them"
    net = model.network
    if net.order is not Order.FIFO or net.lossy or net.duplicating:
        return f"{no} needs a fifo `network` without loss or duplication"
    if net.timed:
        return f"{no} needs an untimed `network` (no deadline: the global tick is not vectorised)"
    if not model.environment.quiet:
        return f"{no} needs a quiet `environment` (no link changes, crashes, senses or commands)"
    if model.layout.sensor is not None:
        return f"{no} takes no sensed reading on ticks (`sensor`)"
    if model.sampler is not None:
        return f"{no} does not sample outcomes (a random walk's `sampler` is set)"
    return None


def _encoded_view(system: Any) -> Callable[[list[int]], Any]:
    """The model's own view of a state vector (a subclass may change `view`)."""
    return lambda vec: system.view(system.encode(vec))


def _system_view() -> Any:
    from protocol.system import System

    return System.view


class Frontier:
    """The numpy expansion of runs of a `System`'s BFS queue, into a `FlatStore`.

    ``label(i, key)`` labels new state ``i`` (the explorer's own: used for `OVERFLOW`),
    ``label_batch(first, values)`` the new states from ``first`` on given ``values(p)``, each
    property's values on them (`protocol.checker.frontier_labels.Values`); ``terminal``
    collects the states without successors, as the Python core does.
    """

    def __init__(
        self,
        system: Any,
        store: FlatStore,
        label: Callable[[int, Key], None],
        label_batch: Callable[[int, Callable[[Property], Bools], Callable[[int], Key], int], None],
        terminal: list[int],
        *,
        symmetry: Symmetry | None = None,
    ) -> None:
        self.system, self.store, self.label, self.terminal = system, store, label, terminal
        self.orbits = None if symmetry is None else Orbits(system, symmetry)
        self.label_batch = label_batch
        self.values: dict[int, Values] = {}
        self.traced = type(system).view is _system_view()
        layout = system.layout
        self.n, self.slots = system.n, layout.slots
        self.dtype = np.dtype("<u2" if layout.word == 16 else "<u4")
        self.limit = (1 << layout.word) - 1
        self.width = self.slots * self.dtype.itemsize
        steps = system.steps
        self.outcomes = Outcomes()
        self.pops = LazyTable(self._pop, 1)
        self.pushes = LazyTable(lambda mid, cid: self._fits(steps.push(cid, mid)), 2)
        self.ticks = LazyTable(lambda sid: self._group(sid, TICK, None), 1)
        self.deliveries: list[tuple[int, int, int]] = []  # (slot, receiver, port)
        self.receives: dict[int, LazyTable] = {}
        for ch in range(system.channels):
            dst = system.wiring.dst[ch]
            port = int(dst.port)
            self.deliveries.append((layout.channel_slot(ch), dst.module, port))
            if port not in self.receives:
                self.receives[port] = LazyTable(
                    lambda mid, sid, port=port: self._group(sid, RECEIVE, (port, mid)), 2
                )
        ports = 1 + max([5, *(p for _, p in system.wiring.routes)])
        # The slot each (module, port) sends into; the last column (port -1: no send) is -1.
        self.route = np.full((self.n, ports + 1), -1, dtype=np.int64)
        for (m, port), ch in system.wiring.routes.items():
            self.route[m, port] = layout.channel_slot(ch)
        # The columns a step of module m can change: its slot, the channels it sends into,
        # the overflow flag (an overflow zeroes every slot, and sets the flag).
        self.touched = [
            sorted({m, self.slots, *(int(c) for c in self.route[m] if c >= 0)})
            for m in range(self.n)
        ]
        self.ticking = system.ticks
        self.starting = system.startup is Startup.INTERLEAVED
        self.actions = len(self.deliveries) + self.n * (int(self.ticking) + int(self.starting))
        self.start: int | None = None  # the group of a module's start (made when first met)

    # -- filling the tables from the system's own code ------------------------------------
    def _fits(self, value: int) -> int:
        if value > self.limit:
            raise StateLimitError(
                f"more than {self.limit} distinct values in one table: use wide=True"
            )
        return value

    def _pop(self, cid: int) -> int:
        mid, rest = self.system.steps.pop(cid, 0)
        return int(mid) << 32 | self._fits(rest)

    def _group(self, sid: int, kind: int, arg: Any) -> int:
        """The group of the outcomes of event ``kind`` with ``arg`` on local state ``sid``, as
        the system takes it: a delivery to a crashed module only pops the channel, one to a
        module not started starts it first (each start outcome, then each outcome of the
        receive on it, their sends in that order: `protocol.transitions.Transitions._deliver`)."""
        steps = self.system.steps
        if kind == RECEIVE and sid == CRASHED_ID:
            outs: tuple[StepOut, ...] = (StepOut(Fraction(1), CRASHED_ID, (), ()),)
        elif kind == RECEIVE and sid == NOT_STARTED_ID:
            outs = tuple(
                StepOut(
                    a.probability * b.probability, b.state, a.sends + b.sends, a.effects + b.effects
                )
                for a in steps.step(steps.initial_id, START, None)
                for b in steps.step(a.state, RECEIVE, arg)
            )
        else:
            outs = steps.step(sid, kind, arg)
        for o in outs:
            self._fits(o.state)
        return self.outcomes.add(outs)

    # -- one run ---------------------------------------------------------------------------
    def rows(self, start: int, stop: int) -> npt.NDArray[Any]:
        """The state vectors of states ``start .. stop - 1``, as rows (a copy)."""
        raw = np.frombuffer(
            self.store.data,
            dtype=self.dtype,
            count=(stop - start) * self.slots,
            offset=start * self.width,
        )
        out = raw.reshape(-1, self.slots).copy()
        del raw
        return out

    def expand_run(self, i: int, end: int, max_states: int | None) -> tuple[int, int]:
        """Expand states ``i .. end - 1``: the contract of the Python core's run (new states
        numbered, parented and labelled in the same order, the same transitions counted,
        under ``max_states`` the same stop). Returns how far it got and the transitions."""
        store = self.store
        vectors = self.rows(i, end)
        overflow = store.get(OVERFLOW)
        cand, owner = self._successors(vectors)
        if self.orbits is not None:
            cand = self.orbits.canonical(cand)
        per = np.bincount(owner, minlength=end - i)
        ends = np.cumsum(per)
        stuck = (np.flatnonzero(per == 0) + i).tolist()
        if overflow is not None and i <= overflow < end:
            stuck = [s for s in stuck if s != overflow]
        first, _ = distinct_rows(cand, groups=False)
        over = cand[first, self.slots] == 1
        found = np.full(first.size, -1, dtype=np.int64)
        plain = first[~over]
        keys = np.ascontiguousarray(cand[plain, : self.slots]).view(np.uint8)
        found[~over] = store.find_rows(keys.reshape(plain.size, self.width))
        if over.any():
            found[over] = -1 if overflow is None else overflow
        new = first[found < 0]
        parents = (owner[new] + i).tolist()
        done = end
        if max_states is not None and len(store) + new.size >= max_states:
            room = max_states - len(store)
            done = min(end, parents[room - 1] + 1)
            kept = bisect_right(parents, done - 1)
            new, parents = new[:kept], parents[:kept]
        self._add(cand, new, parents)
        self.terminal.extend(s for s in stuck if s < done)
        return done, int(ends[done - i - 1]) if done > i else 0

    def _add(self, cand: npt.NDArray[Any], new: Ints, parents: list[int]) -> None:
        """Store and label the new states (candidate rows ``new``, in order)."""
        store, w = self.store, self.width
        flags = cand[new, self.slots] == 1
        cut = int(np.flatnonzero(flags)[0]) if flags.any() else new.size
        pieces = [(new[:cut], parents[:cut])]
        if cut < new.size:
            pieces += [
                (new[cut : cut + 1], parents[cut : cut + 1]),
                (new[cut + 1 :], parents[cut + 1 :]),
            ]
        for n, (rows, owners) in enumerate(pieces):
            if n == 1:  # the overflow key, where it was found
                j, _ = store.add(OVERFLOW, owners[0])
                self._label_all(j, [OVERFLOW])
                continue
            if not rows.size:
                continue
            vectors = np.ascontiguousarray(cand[rows, : self.slots])
            first_id = store.extend_rows(vectors.view(np.uint8).reshape(rows.size, w), owners)

            def values(prop: Property, vectors: npt.NDArray[Any] = vectors) -> Bools:
                return self._values(prop).of(vectors)

            def key(k: int, vectors: npt.NDArray[Any] = vectors) -> Key:
                found: bytes = vectors[k].tobytes()
                return found

            try:
                self.label_batch(first_id, values, key, rows.size)
            except KeyboardInterrupt:
                store.truncate(first_id)  # keep only labelled states (the explorer trims
                raise  # their labels)

    def _values(self, prop: Property) -> Values:
        found = self.values.get(id(prop))
        if found is None:
            system = self.system
            view = (lambda vec: View(system, vec)) if self.traced else _encoded_view(system)
            found = self.values[id(prop)] = Values(prop, system, view, traced=self.traced)
        return found

    def _label_all(self, first_id: int, keys: list[Key]) -> None:
        j = first_id
        try:
            for j, key in enumerate(keys, first_id):
                self.label(j, key)
        except KeyboardInterrupt:
            self.store.truncate(j)  # keep only labelled states (their labels are trimmed
            raise  # by the explorer)

    def _successors(self, vectors: npt.NDArray[Any]) -> tuple[npt.NDArray[Any], Ints]:
        """Every next state of each row, in the Python core's order, as rows of slots plus an
        overflow flag (1: the key is `OVERFLOW`, slots zero); the row each came from."""
        r, s, a_count = vectors.shape[0], self.slots, self.actions
        block = np.empty((r, a_count, s + 1), dtype=self.dtype)
        block[:, :, :s] = vectors[:, None, :]
        block[:, :, s] = 0
        valid = np.zeros((r, a_count), dtype=bool)
        extras: list[tuple[Ints, npt.NDArray[Any], Ints]] = []
        for a, (slot, m, port) in enumerate(self.deliveries):
            cid = vectors[:, slot].astype(np.int64)
            rows = np.flatnonzero(cid != EMPTY)
            if not rows.size:
                continue
            sid = vectors[rows, m].astype(np.int64)
            popped = self.pops.get(cid[rows])
            mid, rest = popped >> 32, popped & 0xFFFFFFFF
            groups = self.receives[port].get(mid, sid)
            view = block[:, a]
            view[rows, slot] = rest
            self._outcomes(view, valid[:, a], rows, m, groups, a=a, extras=extras)
        if self.ticking:
            for m in range(self.n):
                a = len(self.deliveries) + m
                sid = vectors[:, m].astype(np.int64)
                rows = np.flatnonzero(sid > NOT_STARTED_ID)
                if not rows.size:
                    continue
                groups = self.ticks.get(sid[rows])
                self._outcomes(block[:, a], valid[:, a], rows, m, groups, a=a, extras=extras)
        if self.starting:
            for m in range(self.n):
                a = len(self.deliveries) + self.n * int(self.ticking) + m
                rows = np.flatnonzero(vectors[:, m] == NOT_STARTED_ID)
                if not rows.size:
                    continue
                if self.start is None:
                    self.start = self._group(self.system.steps.initial_id, START, None)
                groups = np.full(rows.size, self.start, dtype=np.int64)
                self._outcomes(block[:, a], valid[:, a], rows, m, groups, a=a, extras=extras)
        at = np.flatnonzero(valid.reshape(-1))
        cand = block.reshape(r * a_count, s + 1)[at]
        owner = at // a_count
        if extras:
            ordinals = np.concatenate([at << _ORDINAL, *(o for o, _, _ in extras)])
            order = np.argsort(ordinals, kind="stable")
            cand = np.concatenate([cand, *(c for _, c, _ in extras)])[order]
            owner = np.concatenate([owner, *(w for _, _, w in extras)])[order]
        return cand, owner

    def _outcomes(
        self,
        view: npt.NDArray[Any],
        valid: npt.NDArray[np.bool_],
        rows: Ints,
        m: int,
        groups: Ints,
        *,
        a: int,
        extras: list[tuple[Ints, npt.NDArray[Any], Ints]],
    ) -> None:
        """Module ``m`` takes the step of ``groups`` in ``rows`` of ``view`` (one action's
        rows, the channel already popped): outcome 0 in place, the others into ``extras``
        (sort ordinal, row, owner), each action's equal keys merged (first kept)."""
        count = self.outcomes.count[groups]
        valid[rows[count > 0]] = True
        multi = np.flatnonzero(count > 1)
        base = view[rows[multi]] if multi.size else None  # a copy: before outcome 0
        self._apply(view, rows, m, groups, 0)
        if base is None:
            return
        mrows, mgroups, mcount = rows[multi], groups[multi], count[multi]
        most = int(mcount.max())
        every = np.empty((multi.size, most, base.shape[1]), dtype=self.dtype)
        every[:] = base[:, None, :]
        every[:, 0] = view[mrows]
        for k in range(1, most):
            sel = np.flatnonzero(mcount > k)
            layer = every[:, k]
            self._apply(layer, sel, m, mgroups[sel], k)
            keep = mcount > k
            touched = self.touched[m]  # outcomes of one action differ only there
            mine = layer[:, touched]
            for earlier in range(k):
                keep &= ~np.all(mine == every[:, earlier][:, touched], axis=1)
            sel = np.flatnonzero(keep)
            if sel.size:
                ordinal = ((mrows[sel] * self.actions + a) << _ORDINAL) + k
                extras.append((ordinal, layer[sel], mrows[sel]))

    def _apply(self, view: npt.NDArray[Any], rows: Ints, m: int, groups: Ints, k: int) -> None:
        """Rows ``rows`` of ``view`` after module ``m`` takes outcome ``k`` of ``groups``: its
        next local state, then each send appended to its channel (an overflow flags the row
        and zeroes its slots, so every overflow is the same key)."""
        if not rows.size:
            return
        out, s = self.outcomes, self.slots
        view[rows, m] = out.state[groups, k]
        sends = out.sends[groups, k]
        most = int(sends.max())
        if not most:
            return
        route = self.route[m]
        flagged = False
        for j in range(most):
            slot = route[out.port[groups, k, j]]
            sel = np.flatnonzero((slot >= 0) & (view[rows, s] == 0))
            if not sel.size:
                continue
            at, where = rows[sel], slot[sel]
            cur = view[at, where].astype(np.int64)
            new = self.pushes.get(out.message[groups[sel], k, j], cur)
            over = new < 0
            if over.any():
                flagged = True
                view[at[over], s] = 1
                fine = ~over
                at, where, new = at[fine], where[fine], new[fine]
            view[at, where] = new
        if flagged:
            gone = rows[view[rows, s] == 1]
            view[gone, :s] = 0
