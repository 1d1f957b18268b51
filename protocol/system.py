"""Modules running one automaton over a network and an environment: a checkable `Model`.

The state of the whole system is a vector of small integers, compressed the way SPIN's
COLLAPSE mode does it: every module's local state, every channel's contents and every message
is interned once in a table, and a global state stores only their indices (plus a bitmask of
present links and the environment's remaining budgets), packed into a ``bytes`` key. Steps
of the automaton and channel operations are memoised on those indices, so exploring a state
space costs dictionary look-ups, not protocol code, once each local situation has been seen.

Slots of the vector::

    [module 0 .. n-1 | channel 0 .. 2L-1 | link-mask words | budgets (only if any) | world]

The *world* slots (none unless ``world`` is given) hold global values that no module owns,
such as the orientation of the whole loop; a subclass gives them meaning (see
`specs.world.WorldSystem`). With ``sensor`` set, one of them names the reading every module
senses at each of its ticks: the tick is ``Sense(reading)`` then ``Tick``, as a module's
control loop samples its accelerometer.

Potential link ``l`` (the topology's links, then the environment's attachable ones) has two
directed channels: ``2l`` carries messages from ``link.a`` to ``link.b``, ``2l + 1`` back.
"""

from __future__ import annotations

import random
import struct
from collections.abc import Hashable, Iterable, Sequence
from fractions import Fraction
from typing import Any, NamedTuple

from protocol import narration
from protocol.automaton import (
    Automaton,
    AutomatonError,
    Effect,
    Outcome,
    Send,
    check_outcomes,
)
from protocol.automaton import Command as CommandEvent
from protocol.automaton import Receive as ReceiveEvent
from protocol.automaton import Sense as SenseEvent
from protocol.automaton import Start as StartEvent
from protocol.automaton import Tick as TickEvent
from protocol.automaton import Update as UpdateEvent
from protocol.checker.model import OVERFLOW, Action, ActionKind, Branches, Key, Successors
from protocol.checker.por import Vocabulary, system_vocabulary
from protocol.narration import Footprint
from protocol.network import Environment, Network, NetworkError, Order, Overflow, Startup
from protocol.slots import (
    COMMAND,
    CRASHED,
    CRASHED_ID,
    EMPTY,
    NOT_STARTED,
    NOT_STARTED_ID,
    RECEIVE,
    SENSE,
    START,
    TICK,
    UPDATE,
)
from protocol.topology import End, Link, Port, Topology
from protocol.view import View

__all__ = ["CRASHED", "NOT_STARTED", "Footprint", "StateLimitError", "System", "View"]


_ONE = Fraction(1)
_ENV_KINDS = frozenset({"attach", "detach", "crash", "restart", "sense", "command"})


class StateLimitError(ValueError):
    """A table outgrew the packed width (pass ``wide=True``), or a model is misdescribed."""


class _Table:
    """Values interned to consecutive integers."""

    __slots__ = ("ids", "values")

    def __init__(self, reserved: Iterable[Hashable] = ()) -> None:
        self.values: list[Any] = list(reserved)
        self.ids: dict[Hashable, int] = {v: i for i, v in enumerate(self.values)}

    def id(self, value: Hashable) -> int:
        found = self.ids.get(value)
        if found is None:
            found = self.ids[value] = len(self.values)
            self.values.append(value)
        return found


class StepOut(NamedTuple):
    """One outcome of a memoised automaton step, in interned form."""

    probability: Fraction
    state: int
    sends: tuple[tuple[int, int], ...]  # (port, message id)
    effects: tuple[Effect, ...]


class System:
    """``topology.modules`` anonymous modules, each running ``automaton``, over ``network``.

    Parameters
    ----------
    topology
        The initial configuration.
    automaton
        The program every module runs (one object: modules are anonymous).
    network
        Channel semantics and time model.
    environment
        What the world may do, with budgets.
    startup
        All modules start together at time 0 (default), or each when the scheduler chooses (a
        message to a module that has not started starts it first).
    ticks
        Whether modules have clocks at all; protocols without timers run faster without them.
    wide
        Pack state indices in 32 bits instead of 16 (for more than 65,535 distinct values).
    initial
        Explicit initial local states, one tuple per initial configuration (each already
        started: no `Start` event follows). Use it for a designated initiator, which breaks
        anonymity on purpose; symmetry reduction then keeps only the permutations that map
        the initial configurations onto themselves.
    world
        Initial values of the world slots (global, unowned; permutations leave them alone).
    sensor
        Index of the world slot that holds the index, in ``environment.readings``, of the
        reading every module senses on each tick (``None``: ticks sense nothing).
    """

    def __init__(
        self,
        topology: Topology,
        automaton: Automaton[Any],
        *,
        network: Network | None = None,
        environment: Environment | None = None,
        startup: Startup = Startup.TOGETHER,
        ticks: bool = True,
        wide: bool = False,
        initial: Sequence[Sequence[Hashable]] | None = None,
        world: Sequence[int] = (),
        sensor: int | None = None,
    ) -> None:
        self.topology, self.automaton = topology, automaton
        self.network = network or Network()
        self.environment = env = environment or Environment()
        self.startup, self.ticks, self.n = startup, ticks, topology.modules
        self.links = _potential_links(topology, env)
        self._attachable = tuple(self.links.index(lk) for lk in env.attach)
        self._detachable = tuple(self.links.index(lk) for lk in env.detach)
        for m in env.crash:
            if not 0 <= m < self.n:
                raise NetworkError(f"module {m} may crash but the topology has {self.n} modules")
        self._src = [lk.a if ch % 2 == 0 else lk.b for lk in self.links for ch in (0, 1)]
        self._dst = [lk.b if ch % 2 == 0 else lk.a for lk in self.links for ch in (0, 1)]
        self._out: dict[tuple[int, int], list[tuple[int, int]]] = {}
        for ch, end in enumerate(self._src):
            self._out.setdefault((end.module, int(end.port)), []).append((ch // 2, ch))
        self.channels = 2 * len(self.links)
        # Without topology changes each end sends into one fixed channel (or nowhere).
        self._static = not (env.changes and (env.attach or env.detach))
        present = {i for i, lk in enumerate(self.links) if lk in topology.links}
        self._route = {
            key: self.n + ch
            for key, chans in self._out.items()
            for lk, ch in chans
            if lk in present
        }
        self._word = 32 if wide else 16
        self._typecode = "I" if wide else "H"
        self._mask_slot = self.n + self.channels
        self._mask_words = max(1, -(-len(self.links) // self._word))
        self._budget_slot = self._mask_slot + self._mask_words
        self.world_slot = self._budget_slot + (0 if env.quiet else 4)
        """The first world slot (``slots`` when there are none)."""
        self.world_initial = tuple(world)
        if sensor is not None and not 0 <= sensor < len(self.world_initial):
            raise NetworkError(f"sensor slot {sensor} is not one of {len(world)} world slots")
        if sensor is not None and not env.readings:
            raise NetworkError("a sensed tick needs environment readings to sense")
        self._sensor = None if sensor is None else self.world_slot + sensor
        self.slots = self.world_slot + len(self.world_initial)
        self._tick_action = [Action("tick", m) for m in range(self.n)]
        self._deliver_action = [Action("deliver", ch, 0) for ch in range(self.channels)]
        layout = struct.Struct(f"<{self.slots}{self._typecode}")
        self._pack, self._unpack = layout.pack, layout.unpack
        self.states = _Table([CRASHED, NOT_STARTED])
        self.messages = _Table()
        self.contents = _Table([()])
        self._initial_id = self.states.id(automaton.initial())
        self._step_memo: dict[tuple[int, int, Any], tuple[StepOut, ...]] = {}
        self._pop_memo: dict[tuple[int, int], tuple[Any, int]] = {}
        self._push_memo: dict[tuple[int, int], int] = {}
        self._age_memo: dict[int, int] = {}
        self._topologies: dict[tuple[int, ...], Topology] = {}
        self.sampler: random.Random | None = None
        """When set, a step with several outcomes yields one, drawn with this generator, and
        the branch carries its probability: for random walks (`protocol.checker.simulate`)
        on models whose global ticks would multiply out every module's draws."""
        self.explicit_initial = None if initial is None else tuple(tuple(c) for c in initial)
        for config in self.explicit_initial or ():
            if len(config) != self.n:
                raise NetworkError(
                    f"an initial configuration needs {self.n} module states, got {len(config)}"
                )

    # -- packing ----------------------------------------------------------------------------
    def encode(self, vec: Sequence[int]) -> bytes:
        try:
            return self._pack(*vec)
        except struct.error:
            raise StateLimitError(
                f"more than {2**self._word - 1} distinct values in one table: use wide=True"
            ) from None

    def decode(self, key: Key) -> list[int]:
        return list(self._unpack(key))  # type: ignore[arg-type]

    def _mask(self, vec: Sequence[int]) -> int:
        words = vec[self._mask_slot : self._budget_slot]
        return sum(w << (self._word * i) for i, w in enumerate(words))

    def _set_mask(self, vec: list[int], mask: int) -> None:
        full = (1 << self._word) - 1
        for i in range(self._mask_words):
            vec[self._mask_slot + i] = (mask >> (self._word * i)) & full

    # -- memoised pieces --------------------------------------------------------------------
    def _step(self, sid: int, kind: int, arg: Any = None) -> tuple[StepOut, ...]:
        memo_key = (sid, kind, arg)
        found = self._step_memo.get(memo_key)
        if found is not None:
            return found
        state = self.states.values[sid]
        if kind == TICK and arg is not None:
            outcomes = self._sensed_tick(state, arg)
        else:
            event = self._event(kind, arg)
            outcomes = self.automaton.step(state, event)
            check_outcomes(outcomes, where=f"{self.automaton.name}.step(..., {event!r})")
        declared = self.automaton.sends_on
        if declared is not None:
            for o in outcomes:
                for e in o.effects:
                    if isinstance(e, Send) and e.port not in declared:
                        raise AutomatonError(
                            f"{self.automaton.name} sends on {e.port} but declares "
                            f"sends_on={sorted(p.name for p in declared)}"
                        )
        found = tuple(
            StepOut(
                Fraction(o.probability),
                self.states.id(o.state),
                tuple(
                    (int(e.port), self.messages.id(e.msg)) for e in o.effects if isinstance(e, Send)
                ),
                o.effects,
            )
            for o in outcomes
        )
        self._step_memo[memo_key] = found
        return found

    def _sensed_tick(self, state: Hashable, reading: int) -> tuple[Outcome[Any], ...]:
        """``Sense(readings[reading])`` then ``Tick``, as one step (outcomes multiplied)."""
        sense = SenseEvent(self.environment.readings[reading])
        first = self.automaton.step(state, sense)
        check_outcomes(first, where=f"{self.automaton.name}.step(..., {sense!r})")
        out: dict[tuple[Hashable, tuple[Effect, ...]], Fraction] = {}
        for a in first:
            second = self.automaton.step(a.state, TickEvent())
            check_outcomes(second, where=f"{self.automaton.name}.step(..., Tick())")
            for b in second:
                key = (b.state, a.effects + b.effects)
                out[key] = out.get(key, Fraction(0)) + a.probability * b.probability
        return tuple(Outcome(p, st, eff) for (st, eff), p in out.items())

    def _event(self, kind: int, arg: Any) -> Any:
        if kind == START:
            return StartEvent()
        if kind == TICK:
            return TickEvent()
        if kind == RECEIVE:
            return ReceiveEvent(Port(arg[0]), self.messages.values[arg[1]])
        if kind == SENSE:
            return SenseEvent(self.environment.readings[arg])
        if kind == UPDATE:
            return UpdateEvent(*arg)
        return CommandEvent(self.environment.commands[arg])

    def tell(
        self, p: Fraction, vec: list[int], module: int, layer: str, value: Hashable
    ) -> list[tuple[Fraction, list[int] | None]]:
        """``vec`` after ``module`` receives ``Update(layer, value)`` from outside it (an
        oracle of the checker): its outcomes, weighted (None where a channel overflowed)."""
        return self._apply(p, vec, module, UPDATE, (layer, value))

    def _pop(self, cid: int, index: int) -> tuple[Any, int]:
        found = self._pop_memo.get((cid, index))
        if found is None:
            content = self.contents.values[cid]
            rest = content[:index] + content[index + 1 :]
            found = self._pop_memo[(cid, index)] = (content[index], self.contents.id(rest))
        return found

    def _push_one(self, cid: int, mid: int) -> int:
        """The channel after appending message ``mid``: -1 on overflow-fail, same id on drop."""
        found = self._push_memo.get((cid, mid))
        if found is None:
            content = self.contents.values[cid]
            cap = self.network.capacity
            if cap is not None and len(content) >= cap:
                found = -1 if self.network.overflow is Overflow.FAIL else cid
            else:
                entry = (mid, 0) if self.network.timed else mid
                new = (*content, entry)
                if self.network.order is Order.UNORDERED:
                    new = tuple(sorted(new))
                found = self.contents.id(new)
            self._push_memo[(cid, mid)] = found
        return found

    def _age(self, cid: int) -> int:
        """The channel one tick later, or -1 when a message there has reached the deadline."""
        found = self._age_memo.get(cid)
        if found is None:
            content = self.contents.values[cid]
            deadline = self.network.deadline
            assert deadline is not None
            if any(age >= deadline for _, age in content):
                found = -1
            else:
                found = self.contents.id(tuple((m, age + 1) for m, age in content))
            self._age_memo[cid] = found
        return found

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
        mask = self._mask(vec)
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

    # -- the model interface ----------------------------------------------------------------
    def initial(self) -> Branches:
        vec = [NOT_STARTED_ID] * self.n + [EMPTY] * self.channels + [0] * self._mask_words
        self._set_mask(
            vec, sum(1 << i for i, lk in enumerate(self.links) if lk in self.topology.links)
        )
        if not self.environment.quiet:
            vec += list(self.environment.budgets)
        vec += list(self.world_initial)
        if self.explicit_initial is not None:
            configs = [
                [self.states.id(s) for s in c] + vec[self.n :] for c in self.explicit_initial
            ]
            share = Fraction(1, len(configs))
            return _merge(self, [(share, v) for v in configs])
        if self.startup is Startup.INTERLEAVED:
            return [(_ONE, self.encode(vec))]
        branches: list[tuple[Fraction, list[int] | None]] = [(_ONE, vec)]
        for m in range(self.n):
            branches = [
                b for p, v in branches for b in self._apply(p, v, m, START, None, fresh=True)
            ]
        return _merge(self, branches)

    def _apply(
        self,
        p: Fraction,
        vec: list[int] | None,
        m: int,
        kind: int,
        arg: Any,
        *,
        fresh: bool = False,
    ) -> list[tuple[Fraction, list[int] | None]]:
        """Run one event on module ``m`` of ``vec``; None stands for an overflowed channel."""
        if vec is None:
            return [(p, None)]
        sid = self._initial_id if fresh else vec[m]
        outs = self._step_memo.get((sid, kind, arg)) or self._step(sid, kind, arg)
        if len(outs) == 1:  # the common, certain case: no Fraction arithmetic
            return [(p, self._certain(vec, m, outs[0]))]
        if self.sampler is not None:  # a random walk: one outcome, drawn by its weight
            chosen = self._draw(outs)
            return [(p * chosen.probability, self._certain(vec, m, chosen))]
        out: list[tuple[Fraction, list[int] | None]] = []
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

    def _pack_or_overflow(self, vec: list[int] | None) -> Key:
        return OVERFLOW if vec is None else self.encode(vec)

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
                            _merge(self, self._apply(_ONE, vec, m, START, None, fresh=True)),
                        )
                    )
        if not self.environment.quiet:
            self._environment_actions(vec, out)
        return out

    # -- actions and their effects, one at a time (for partial-order reduction) ----------------
    def actions(self, key: Key) -> list[Action]:
        """The actions enabled in ``key``, in the order `successors` lists them.

        ``[(a, self.next(key, a)) for a in self.actions(key)] == self.successors(key)``; a
        subclass that changes `successors` gets both from it (correct, not faster).
        """
        if not self._plain():
            return [a for a, _ in self.successors(key)]
        return self._plain_actions(self.decode(key))

    def next(self, key: Key, action: Action) -> Branches:
        """The distribution over next keys of one enabled ``action`` in ``key``."""
        if not self._plain():
            for a, branches in self.successors(key):
                if a == action:
                    return branches
            raise ValueError(f"{action} is not enabled in {self.describe_state(key)}")
        return self._plain_next(self.decode(key), action)

    # -- the safety fast path: next keys only ---------------------------------------------------
    def next_keys(self, key: Key) -> list[Key] | None:
        """Every next key, action by action (each action's own duplicates merged), in the
        order of `successors`: its keys without actions or probabilities, so no `Fraction`
        is made. For safety checks (`protocol.checker.bfs.explore` without edges). None when
        a subclass changes `successors`, or a random walk samples outcomes."""
        if not self._plain() or self.sampler is not None:
            return None
        return [k for keys in self._keys_by_action(self.decode(key)) for k in keys]

    def _keys_by_action(self, vec: list[int]) -> list[list[Key]]:
        out: list[list[Key]] = []
        n, net = self.n, self.network
        simple = net.order is Order.FIFO and not net.lossy and not net.duplicating
        if simple:
            for ch in range(self.channels):
                if vec[n + ch] != EMPTY:
                    out.append(self._deliver_keys(vec, ch))
        else:
            slow: list[tuple[Action, Branches]] = []
            self._channel_actions(vec, slow)
            out += [[k for _, k in b] for _, b in slow]
        if self.ticks and not net.timed:
            sensed = None if self._sensor is None else vec[self._sensor]
            memo = self._step_memo
            for m in range(n):
                if vec[m] > NOT_STARTED_ID:
                    step = (vec[m], TICK, sensed)
                    outs = memo.get(step) or self._step(*step)
                    out.append(self._outcome_keys(vec, m, outs))
        rest: list[tuple[Action, Branches]] = []
        if self.ticks and net.timed:
            self._tick_actions(vec, rest)
        if self.startup is Startup.INTERLEAVED:
            for m in range(n):
                if vec[m] == NOT_STARTED_ID:
                    rest.append(
                        (
                            Action(ActionKind.START, m),
                            self._plain_next(vec, Action(ActionKind.START, m)),
                        )
                    )
        if not self.environment.quiet:
            self._environment_actions(vec, rest)
        out += [[k for _, k in b] for _, b in rest]
        return out

    def _outcome_keys(self, vec: list[int], m: int, outs: tuple[StepOut, ...]) -> list[Key]:
        """The keys after module ``m`` takes each outcome (merged, first occurrence kept)."""
        if len(outs) == 1:
            return [self._pack_or_overflow(self._certain(vec, m, outs[0]))]
        return list(dict.fromkeys(self._pack_or_overflow(self._certain(vec, m, o)) for o in outs))

    def _deliver_keys(self, vec: list[int], ch: int) -> list[Key]:
        """`_deliver` of a FIFO channel's head, keys only."""
        slot = n_slot = self.n + ch
        popped = self._pop_memo.get((vec[slot], 0)) or self._pop(vec[slot], 0)
        entry, rest = popped
        m = self._dst[ch].module
        sid = vec[m]
        if sid <= NOT_STARTED_ID:
            return [k for _, k in self._deliver(vec, ch, 0)]
        mid = entry[0] if self.network.timed else entry
        arg = (int(self._dst[ch].port), mid)
        outs = self._step_memo.get((sid, RECEIVE, arg)) or self._step(sid, RECEIVE, arg)
        saved, vec[n_slot] = vec[n_slot], rest
        try:
            return self._outcome_keys(vec, m, outs)
        finally:
            vec[n_slot] = saved

    def _plain(self) -> bool:
        """Whether `successors` is this class's own composition of System's pieces."""
        return type(self).successors is System.successors

    def _plain_actions(self, vec: list[int]) -> list[Action]:
        out: list[Action] = []
        net, n = self.network, self.n
        for ch in range(self.channels):
            cid = vec[n + ch]
            if cid == EMPTY:
                continue
            content = self.contents.values[cid]
            indices = [0] if net.order is Order.FIFO else _first_indices(content)
            out += [Action(ActionKind.DELIVER, ch, idx) for idx in indices]
            if net.lossy:
                out += [Action(ActionKind.DROP, ch, idx) for idx in indices]
            if net.duplicating and net.capacity is not None and len(content) < net.capacity:
                out += [Action(ActionKind.DUP, ch, idx) for idx in indices]
        live = [m for m in range(n) if vec[m] > NOT_STARTED_ID]
        if self.ticks and not net.timed:
            out += [self._tick_action[m] for m in live]
        elif self.ticks and all(
            vec[n + ch] == EMPTY or self._age(vec[n + ch]) >= 0 for ch in range(self.channels)
        ):
            out.append(Action(ActionKind.TICK))
        if self.startup is Startup.INTERLEAVED:
            out += [Action(ActionKind.START, m) for m in range(n) if vec[m] == NOT_STARTED_ID]
        if not self.environment.quiet:
            out += self._environment_enabled(vec, live)
        return out

    def _environment_enabled(self, vec: list[int], live: list[int]) -> list[Action]:
        env, b = self.environment, self._budget_slot
        changes, crashes, senses, commands = vec[b : b + 4]
        out: list[Action] = []
        if changes:
            mask = self._mask(vec)
            used = {e for i, lk in enumerate(self.links) if mask >> i & 1 for e in lk.ends}
            out += [
                Action(ActionKind.ATTACH, i)
                for i in self._attachable
                if not mask >> i & 1 and not set(self.links[i].ends) & used
            ]
            out += [Action(ActionKind.DETACH, i) for i in self._detachable if mask >> i & 1]
        if crashes:
            out += [Action(ActionKind.CRASH, m) for m in env.crash if vec[m] != CRASHED_ID]
        if env.restarts:
            out += [Action(ActionKind.RESTART, m) for m in range(self.n) if vec[m] == CRASHED_ID]
        if senses:
            out += [Action(ActionKind.SENSE, m, r) for r in range(len(env.readings)) for m in live]
        for c in range(len(env.commands)) if commands else ():
            targets = [-1] if env.broadcast else live
            out += [Action(ActionKind.COMMAND, m, c) for m in targets]
        return out

    def _plain_next(self, vec: list[int], action: Action) -> Branches:
        kind, a, b = action
        if kind == ActionKind.DELIVER:
            return self._deliver(vec, a, b)
        if kind == ActionKind.TICK and a >= 0:
            sensed = None if self._sensor is None else vec[self._sensor]
            return _merge(self, self._apply(_ONE, vec, a, TICK, sensed))
        if kind == ActionKind.START:
            return _merge(self, self._apply(_ONE, vec, a, START, None, fresh=True))
        out: list[tuple[Action, Branches]] = []
        if kind in (ActionKind.DROP, ActionKind.DUP):
            self._channel_actions(vec, out)
        elif kind == ActionKind.TICK:
            self._tick_actions(vec, out)
        else:
            self._environment_actions(vec, out)
        for found, branches in out:
            if found == action:
                return branches
        raise ValueError(f"{action} is not enabled in {self.describe_state(self.encode(vec))}")

    def _channel_actions(self, vec: list[int], out: list[tuple[Action, Branches]]) -> None:
        net = self.network
        for ch in range(self.channels):
            cid = vec[self.n + ch]
            if cid == EMPTY:
                continue
            content = self.contents.values[cid]
            indices = [0] if net.order is Order.FIFO else _first_indices(content)
            for idx in indices:
                act = self._deliver_action[ch] if idx == 0 else Action("deliver", ch, idx)
                out.append((act, self._deliver(vec, ch, idx)))
            for idx in indices if net.lossy else ():
                w = vec.copy()
                w[self.n + ch] = self._pop(cid, idx)[1]
                out.append((Action("drop", ch, idx), [(_ONE, self.encode(w))]))
            if net.duplicating and net.capacity is not None and len(content) < net.capacity:
                for idx in indices:
                    entry = content[idx]
                    w = vec.copy()
                    w[self.n + ch] = self._push_one(cid, entry[0] if net.timed else entry)
                    out.append((Action("dup", ch, idx), [(_ONE, self.encode(w))]))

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
                return [(_ONE, self._pack_or_overflow(after))]
        w = vec.copy()
        w[slot] = rest
        if w[m] == CRASHED_ID:
            return [(_ONE, self.encode(w))]
        branches: list[tuple[Fraction, list[int] | None]] = [(_ONE, w)]
        if w[m] == NOT_STARTED_ID:
            branches = self._apply(_ONE, w, m, START, None, fresh=True)
        return _merge(self, [b for p, v in branches for b in self._apply(p, v, m, RECEIVE, arg)])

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
                    out.append((self._tick_action[m], [(_ONE, after)]))
                else:
                    out.append(
                        (
                            self._tick_action[m],
                            _merge(self, self._apply(_ONE, vec, m, TICK, sensed)),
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
        ticked: list[tuple[Fraction, list[int] | None]] = [(_ONE, w)]
        for m in live:
            ticked = [b for p, v in ticked for b in self._apply(p, v, m, TICK, sensed)]
        out.append((Action("tick"), _merge(self, ticked)))

    def _environment_actions(self, vec: list[int], out: list[tuple[Action, Branches]]) -> None:
        env, b = self.environment, self._budget_slot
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
                started = self._apply(_ONE, vec, m, START, None, fresh=True)
                out.append((Action("restart", m), _merge(self, started)))
        live = [m for m in range(self.n) if vec[m] > NOT_STARTED_ID]
        for r in range(len(env.readings)) if senses else ():
            for m in live:
                w = vec.copy()
                w[b + 2] = senses - 1
                out.append((Action("sense", m, r), _merge(self, self._apply(_ONE, w, m, SENSE, r))))
        for c in range(len(env.commands)) if commands else ():
            w = vec.copy()
            w[b + 3] = commands - 1
            for group in [live] if env.broadcast else [[m] for m in live]:
                heard: list[tuple[Fraction, list[int] | None]] = [(_ONE, w)]
                for m in group:
                    heard = [x for p, v in heard for x in self._apply(p, v, m, COMMAND, c)]
                target = -1 if env.broadcast else group[0]
                out.append((Action("command", target, c), _merge(self, heard)))

    def _link_changes(self, vec: list[int], out: list[tuple[Action, Branches]]) -> None:
        mask = self._mask(vec)
        used = {e for i, lk in enumerate(self.links) if mask >> i & 1 for e in lk.ends}
        for i in self._attachable:
            if not mask >> i & 1 and not set(self.links[i].ends) & used:
                out.append((Action("attach", i), self._sure(self._relink(vec, mask | 1 << i, i))))
        for i in self._detachable:
            if mask >> i & 1:
                out.append(
                    (Action("detach", i), self._sure(self._relink(vec, mask & ~(1 << i), i)))
                )

    def _sure(self, vec: list[int]) -> Branches:
        return [(_ONE, self.encode(vec))]

    def _relink(self, vec: list[int], mask: int, link: int) -> list[int]:
        w = vec.copy()
        self._set_mask(w, mask)
        w[self.n + 2 * link] = w[self.n + 2 * link + 1] = EMPTY  # in-flight messages are lost
        w[self._budget_slot] -= 1
        return w

    def por_vocabulary(self) -> Vocabulary:
        """Every transition with its footprint, for partial-order reduction
        (`protocol.checker.por.system_vocabulary`). A subclass that changes `successors`
        must define its own (the reduction refuses a model that does not)."""
        return system_vocabulary(self)

    def footprint(self, key: Key, action: Action) -> Footprint:
        """What ``action`` reads and writes (see `protocol.narration.footprint`)."""
        return narration.footprint(self, key, action)

    def fairness(self, key: Key, action: Action) -> Hashable | None:
        kind = action.kind
        if kind == "deliver":
            if self.network.order is Order.FIFO:
                return ("deliver", action.a)
            vec = self.decode(key)
            entry = self.contents.values[vec[self.n + action.a]][action.b]
            return ("deliver", action.a, entry[0] if self.network.timed else entry)
        if kind in ("tick", "start"):
            return (kind, action.a)
        return None

    def environmental(self, action: Action) -> bool:
        return action.kind in _ENV_KINDS

    def view(self, key: Key) -> View:
        return View(self, self.decode(key))

    def describe_action(self, key: Key, action: Action) -> str:
        return narration.describe_action(self, key, action)

    def describe_state(self, key: Key) -> str:
        return narration.describe_state(self, key)

    def explain(self, key: Key, action: Action, next_key: Key) -> list[tuple[int, Effect]]:
        """The effects each module produced in this step (see `protocol.narration.explain`)."""
        return narration.explain(self, key, action, next_key)

    def linked(self, key: Key, module: int, port: Port) -> bool:
        """Whether ``module.port`` carries a present link in state ``key``."""
        mask = self._mask(self.decode(key))
        return any(mask >> lk & 1 for lk, _ in self._out.get((module, int(port)), ()))

    def topology_of(self, mask: int) -> Topology:
        """The topology of the links present in ``mask`` (memoised)."""
        bits = tuple(i for i in range(len(self.links)) if mask >> i & 1)
        found = self._topologies.get(bits)
        if found is None:
            found = Topology(self.n, (self.links[i] for i in bits), multi=self.topology.multi)
            self._topologies[bits] = found
        return found

    def module_label(self, module: int) -> Hashable:
        """What, beyond its links, sets ``module`` apart for symmetry reduction (nothing:
        modules are anonymous). A subclass that treats modules differently (an oracle that
        names one, a fault for one) returns what differs, so that no automorphism maps it
        onto another."""
        return None

    def channel_ends(self, ch: int) -> tuple[End, End]:
        """The sending and receiving end of directed channel ``ch``."""
        return self._src[ch], self._dst[ch]


def _first_indices(content: tuple[Any, ...]) -> list[int]:
    seen: set[Any] = set()
    out = []
    for i, entry in enumerate(content):
        if entry not in seen:
            seen.add(entry)
            out.append(i)
    return out


def _merge(system: System, branches: list[tuple[Fraction, list[int] | None]]) -> Branches:
    if len(branches) == 1:
        vec = branches[0][1]
        return [(_ONE, OVERFLOW if vec is None else system.encode(vec))]
    merged: dict[Key, Fraction] = {}
    for p, vec in branches:
        key = OVERFLOW if vec is None else system.encode(vec)
        merged[key] = merged.get(key, Fraction(0)) + p
    if len(merged) == 1:
        return [(_ONE, next(iter(merged)))]
    return [(p, key) for key, p in merged.items()]


def _potential_links(topology: Topology, env: Environment) -> tuple[Link, ...]:
    # A link present at the start may also be attachable: once detached, it can close again.
    links = list(topology.links) + [
        lk for lk in dict.fromkeys(env.attach) if lk not in topology.links
    ]
    for lk in env.detach:
        if lk not in links:
            raise NetworkError(f"link {lk} can be detached but is neither present nor attachable")
    for lk in links:
        for end in lk.ends:
            if end.module >= topology.modules:
                raise NetworkError(f"link {lk} names module {end.module} beyond the topology")
    return tuple(links)
