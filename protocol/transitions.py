"""The transitions of a `protocol.system.System` on state vectors, every action at once.

`Transitions` is the part of `System` that turns a state vector into its successors: a local
step applied to one module (`Transitions.tell`, `Transitions.start_afresh`, and the private
``_apply``/``_certain``, which route the step's sends into channels), the initial states, and
`Transitions.successors`, composed of the deliveries (and drops, duplicates) of every
channel, the ticks, the starts and the environment's actions.

It is a base class, not a model of its own: `System.__init__` sets the attributes declared
here (the wiring, the layout, the interned tables and the private aliases the hot paths read).
Subclasses of `System` override `successors` and build on the public hooks (`tell`,
`start_afresh`, ``steps``, ``layout``).
"""

from __future__ import annotations

import random
import struct
from collections.abc import Callable, Hashable, Sequence
from fractions import Fraction
from typing import Any

from protocol.checker.model import OVERFLOW, Action, Branches, Key, Successors
from protocol.interning import LocalSteps, StepOut, Table
from protocol.network import Environment, Network, Order, Startup
from protocol.slots import (
    COMMAND,
    CRASHED_ID,
    EMPTY,
    NOT_STARTED_ID,
    RECEIVE,
    SENSE,
    START,
    TICK,
    UPDATE,
)
from protocol.topology import End, Link, Topology
from protocol.wiring import Layout, Wiring

__all__ = ["ONE", "Transitions", "Vectors", "first_indices", "merge_branches"]

ONE = Fraction(1)

Vectors = list[tuple[Fraction, list[int] | None]]
"""Weighted state vectors; None stands for a channel that overflowed (``OVERFLOW``)."""


class Transitions:
    """Successors of state vectors (see the module docstring)."""

    # -- set by System.__init__ -------------------------------------------------------------
    topology: Topology
    n: int
    channels: int
    ticks: bool
    startup: Startup
    network: Network
    environment: Environment
    wiring: Wiring
    layout: Layout
    links: tuple[Link, ...]
    steps: LocalSteps
    states: Table
    messages: Table
    contents: Table
    sampler: random.Random | None
    world_initial: tuple[int, ...]
    explicit_initial: tuple[tuple[Hashable, ...], ...] | None
    # Private aliases of the wiring, layout and memoised steps, for the hot paths.
    _dst: tuple[End, ...]
    _out: dict[tuple[int, int], tuple[tuple[int, int], ...]]
    _static: bool
    _route: dict[tuple[int, int], int]
    """``(module, port)`` to the *slot* of its channel, for static routes."""
    _sensor: int | None
    _initial_id: int
    _tick_action: list[Action]
    _deliver_action: list[Action]
    _pack: Callable[..., bytes]
    _unpack: Callable[[bytes], tuple[int, ...]]
    _step_memo: dict[tuple[int, int, Any], tuple[StepOut, ...]]
    _step: Callable[..., tuple[StepOut, ...]]
    _pop_memo: dict[tuple[int, int], tuple[Any, int]]
    _pop: Callable[[int, int], tuple[Any, int]]
    _push_memo: dict[tuple[int, int], int]
    _push_one: Callable[[int, int], int]
    _age: Callable[[int], int]

    # -- packing ----------------------------------------------------------------------------
    def encode(self, vec: Sequence[int]) -> bytes:
        """The key of a state vector (`protocol.wiring.StateLimitError` if too wide)."""
        try:
            return self._pack(*vec)
        except struct.error:
            return self.layout.encode(vec)  # raises the error that says why

    def decode(self, key: Key) -> list[int]:
        """The state vector of a key."""
        return list(self._unpack(key))  # type: ignore[arg-type]

    # -- one module's step --------------------------------------------------------------------
    def tell(
        self, p: Fraction, vec: list[int], module: int, layer: str, value: Hashable
    ) -> Vectors:
        """``vec`` after ``module`` receives ``Update(layer, value)`` from outside it (an
        oracle of the checker): its outcomes, weighted (None where a channel overflowed)."""
        return self._apply(p, vec, module, UPDATE, (layer, value))

    def start_afresh(self, p: Fraction, vec: list[int], module: int) -> Vectors:
        """``vec`` after ``module`` starts afresh (a restart, a reboot): from what its state
        keeps across a power loss (`protocol.automaton.Automaton.reboot`; the initial state
        unless a layer keeps something, and always for a crashed module), then `Start`: its
        outcomes, weighted (None where a channel overflowed)."""
        return self._apply(p, vec, module, START, None, fresh=True)

    def _apply(
        self,
        p: Fraction,
        vec: list[int] | None,
        m: int,
        kind: int,
        arg: Any,
        *,
        fresh: bool = False,
    ) -> Vectors:
        """Run one event on module ``m`` of ``vec``; None stands for an overflowed channel."""
        if vec is None:
            return [(p, None)]
        sid = self.steps.rebooted(vec[m]) if fresh else vec[m]
        outs = self._step_memo.get((sid, kind, arg)) or self._step(sid, kind, arg)
        if len(outs) == 1:  # the common, certain case: no Fraction arithmetic
            return [(p, self._certain(vec, m, outs[0]))]
        if self.sampler is not None:  # a random walk: one outcome, drawn by its weight
            chosen = self._draw(outs)
            return [(p * chosen.probability, self._certain(vec, m, chosen))]
        out: Vectors = []
        for o in outs:
            w = vec.copy()
            w[m] = o.state
            out.append((p * o.probability, w if self._send(w, m, o.sends) else None))
        return out

    def _draw(self, outs: tuple[StepOut, ...]) -> StepOut:
        assert self.sampler is not None
        r, total = Fraction(self.sampler.random()), Fraction(0)
        for o in outs:
            total += o.probability
            if r < total:
                return o
        return outs[-1]

    def _certain(self, vec: list[int], m: int, o: StepOut) -> list[int] | None:
        """``vec`` after module ``m`` takes the certain outcome ``o`` (None on overflow)."""
        w = vec.copy()
        w[m] = o.state
        if o.sends:
            if not self._static:
                return w if self._send(w, m, o.sends) else None
            route, push = self._route, self._push_memo
            for port, mid in o.sends:
                slot = route.get((m, port))
                if slot is not None:
                    new = push.get((w[slot], mid))
                    if new is None:
                        new = self._push_one(w[slot], mid)
                    if new < 0:
                        return None
                    w[slot] = new
        return w

    def _send(self, vec: list[int], module: int, sends: tuple[tuple[int, int], ...]) -> bool:
        """Queue ``sends`` from ``module``; False if a channel overflowed (with FAIL)."""
        if not sends:
            return True
        if self._static:
            route = self._route
            for port, mid in sends:
                slot = route.get((module, port))
                if slot is not None:
                    new = self._push_one(vec[slot], mid)
                    if new < 0:
                        return False
                    vec[slot] = new
            return True
        mask = self.layout.mask(vec)
        for port, mid in sends:
            for link, ch in self._out.get((module, port), ()):
                if mask >> link & 1:
                    slot = self.n + ch
                    new = self._push_one(vec[slot], mid)
                    if new < 0:
                        return False
                    vec[slot] = new
                    break
        return True

    def _pack_or_overflow(self, vec: list[int] | None) -> Key:
        return OVERFLOW if vec is None else self.encode(vec)

    # -- the model interface ----------------------------------------------------------------
    def initial(self) -> Branches:
        layout = self.layout
        vec = [NOT_STARTED_ID] * self.n + [EMPTY] * self.channels + [0] * layout.mask_words
        layout.set_mask(vec, self.wiring.initial_mask)
        if not self.environment.quiet:
            vec += list(self.environment.budgets)
        vec += list(self.world_initial)
        if self.explicit_initial is not None:
            configs = [
                [self.states.id(s) for s in c] + vec[self.n :] for c in self.explicit_initial
            ]
            share = Fraction(1, len(configs))
            return merge_branches(self, [(share, v) for v in configs])
        if self.startup is Startup.INTERLEAVED:
            return [(ONE, self.encode(vec))]
        branches: Vectors = [(ONE, vec)]
        for m in range(self.n):
            branches = [
                b for p, v in branches for b in self._apply(p, v, m, START, None, fresh=True)
            ]
        return merge_branches(self, branches)

    def successors(self, key: Key) -> Successors:
        vec = self.decode(key)
        out: list[tuple[Action, Branches]] = []
        self._channel_actions(vec, out)
        self._tick_actions(vec, out)
        if self.startup is Startup.INTERLEAVED:
            for m in range(self.n):
                if vec[m] == NOT_STARTED_ID:
                    out.append(
                        (
                            Action("start", m),
                            merge_branches(self, self._apply(ONE, vec, m, START, None, fresh=True)),
                        )
                    )
        if not self.environment.quiet:
            self._environment_actions(vec, out)
        return out

    # -- the pieces of successors -----------------------------------------------------------
    def _channel_actions(self, vec: list[int], out: list[tuple[Action, Branches]]) -> None:
        net = self.network
        for ch in range(self.channels):
            cid = vec[self.n + ch]
            if cid == EMPTY:
                continue
            content = self.contents.values[cid]
            indices = [0] if net.order is Order.FIFO else first_indices(content)
            for idx in indices:
                act = self._deliver_action[ch] if idx == 0 else Action("deliver", ch, idx)
                out.append((act, self._deliver(vec, ch, idx)))
            for idx in indices if net.lossy else ():
                w = vec.copy()
                w[self.n + ch] = self._pop(cid, idx)[1]
                out.append((Action("drop", ch, idx), [(ONE, self.encode(w))]))
            if net.duplicating and net.capacity is not None and len(content) < net.capacity:
                for idx in indices:
                    entry = content[idx]
                    w = vec.copy()
                    w[self.n + ch] = self._push_one(cid, entry[0] if net.timed else entry)
                    out.append((Action("dup", ch, idx), [(ONE, self.encode(w))]))

    def _deliver(self, vec: list[int], ch: int, idx: int) -> Branches:
        slot = self.n + ch
        popped = self._pop_memo.get((vec[slot], idx)) or self._pop(vec[slot], idx)
        entry, rest = popped
        mid = entry[0] if self.network.timed else entry
        dst = self._dst[ch]
        m = dst.module
        arg = (int(dst.port), mid)
        sid = vec[m]
        if sid > NOT_STARTED_ID:
            outs = self._step_memo.get((sid, RECEIVE, arg)) or self._step(sid, RECEIVE, arg)
            if len(outs) == 1:
                saved, vec[slot] = vec[slot], rest
                after = self._certain(vec, m, outs[0])
                vec[slot] = saved
                return [(ONE, self._pack_or_overflow(after))]
        w = vec.copy()
        w[slot] = rest
        if w[m] == CRASHED_ID:
            return [(ONE, self.encode(w))]
        branches: Vectors = [(ONE, w)]
        if w[m] == NOT_STARTED_ID:
            branches = self._apply(ONE, w, m, START, None, fresh=True)
        return merge_branches(
            self, [b for p, v in branches for b in self._apply(p, v, m, RECEIVE, arg)]
        )

    def _tick_actions(self, vec: list[int], out: list[tuple[Action, Branches]]) -> None:
        if not self.ticks:
            return
        live = [m for m in range(self.n) if vec[m] > NOT_STARTED_ID]
        sensed = None if self._sensor is None else vec[self._sensor]
        if not self.network.timed:
            memo = self._step_memo
            for m in live:
                key = (vec[m], TICK, sensed)
                outs = memo.get(key) or self._step(*key)
                if len(outs) == 1:
                    after = self._pack_or_overflow(self._certain(vec, m, outs[0]))
                    out.append((self._tick_action[m], [(ONE, after)]))
                else:
                    out.append(
                        (
                            self._tick_action[m],
                            merge_branches(self, self._apply(ONE, vec, m, TICK, sensed)),
                        )
                    )
            return
        w = vec.copy()
        for ch in range(self.channels):
            slot = self.n + ch
            if w[slot] != EMPTY:
                aged = self._age(w[slot])
                if aged < 0:
                    return  # a message has waited the full deadline: it must be delivered first
                w[slot] = aged
        ticked: Vectors = [(ONE, w)]
        for m in live:
            ticked = [b for p, v in ticked for b in self._apply(p, v, m, TICK, sensed)]
        out.append((Action("tick"), merge_branches(self, ticked)))

    def _environment_actions(self, vec: list[int], out: list[tuple[Action, Branches]]) -> None:
        env, b = self.environment, self.layout.budget_slot
        changes, crashes, senses, commands = vec[b : b + 4]
        if changes:
            self._link_changes(vec, out)
        for m in env.crash if crashes else ():
            if vec[m] != CRASHED_ID:
                w = vec.copy()
                w[m], w[b + 1] = CRASHED_ID, crashes - 1
                out.append((Action("crash", m), self._sure(w)))
        for m in range(self.n) if env.restarts else ():
            if vec[m] == CRASHED_ID:
                started = self._apply(ONE, vec, m, START, None, fresh=True)
                out.append((Action("restart", m), merge_branches(self, started)))
        live = [m for m in range(self.n) if vec[m] > NOT_STARTED_ID]
        for r in range(len(env.readings)) if senses else ():
            for m in live:
                w = vec.copy()
                w[b + 2] = senses - 1
                sensed = merge_branches(self, self._apply(ONE, w, m, SENSE, r))
                out.append((Action("sense", m, r), sensed))
        for c in range(len(env.commands)) if commands else ():
            w = vec.copy()
            w[b + 3] = commands - 1
            for group in [live] if env.broadcast else [[m] for m in live]:
                heard: Vectors = [(ONE, w)]
                for m in group:
                    heard = [x for p, v in heard for x in self._apply(p, v, m, COMMAND, c)]
                target = -1 if env.broadcast else group[0]
                out.append((Action("command", target, c), merge_branches(self, heard)))

    def _link_changes(self, vec: list[int], out: list[tuple[Action, Branches]]) -> None:
        mask = self.layout.mask(vec)
        links = self.links
        used = {e for i, lk in enumerate(links) if mask >> i & 1 for e in lk.ends}
        for i in self.wiring.attachable:
            if not mask >> i & 1 and not set(links[i].ends) & used:
                out.append((Action("attach", i), self._sure(self._relink(vec, mask | 1 << i, i))))
        for i in self.wiring.detachable:
            if mask >> i & 1:
                out.append(
                    (Action("detach", i), self._sure(self._relink(vec, mask & ~(1 << i), i)))
                )

    def _sure(self, vec: list[int]) -> Branches:
        return [(ONE, self.encode(vec))]

    def _relink(self, vec: list[int], mask: int, link: int) -> list[int]:
        w = vec.copy()
        self.layout.set_mask(w, mask)
        w[self.n + 2 * link] = w[self.n + 2 * link + 1] = EMPTY  # in-flight messages are lost
        w[self.layout.budget_slot] -= 1
        return w


def first_indices(content: tuple[Any, ...]) -> list[int]:
    """The index of the first occurrence of each distinct entry of a channel."""
    seen: set[Any] = set()
    out = []
    for i, entry in enumerate(content):
        if entry not in seen:
            seen.add(entry)
            out.append(i)
    return out


def merge_branches(system: Transitions, branches: Vectors) -> Branches:
    """Weighted vectors as a distribution over keys (equal keys merged, first order kept)."""
    if len(branches) == 1:
        vec = branches[0][1]
        return [(ONE, OVERFLOW if vec is None else system.encode(vec))]
    merged: dict[Key, Fraction] = {}
    for p, vec in branches:
        key = OVERFLOW if vec is None else system.encode(vec)
        merged[key] = merged.get(key, Fraction(0)) + p
    if len(merged) == 1:
        return [(ONE, next(iter(merged)))]
    return [(p, key) for key, p in merged.items()]
