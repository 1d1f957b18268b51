"""Interned values and memoised local steps: what makes exploring a `System` cheap.

A global state of `protocol.system.System` stores indices, not values: every module's local
state, every message and every channel's contents is interned once in a `Table`. `LocalSteps`
holds the three tables and memoises, on those indices, the automaton's steps (`LocalSteps.step`)
and the channel operations (`LocalSteps.pop`, `LocalSteps.push`, `LocalSteps.aged`), so once a
local situation has been seen, exploring costs dictionary look-ups, not protocol code.

Nothing here knows about state vectors, links or modules' positions (see `protocol.wiring`).

Examples
--------
>>> from protocol.automaton import Automaton, Send, Start, stay
>>> from protocol.network import Environment, Network
>>> from protocol.slots import EMPTY, START
>>> from protocol.topology import Port
>>> class Hello(Automaton[int]):
...     def initial(self): return 0
...     def step(self, state, event):
...         return stay(1, Send(Port.BACK, "hi")) if isinstance(event, Start) else stay(state)
>>> steps = LocalSteps(Hello(), Network(), Environment())
>>> (out,) = steps.step(steps.initial_id, START)
>>> steps.states.values[out.state], out.sends, steps.messages.values[out.sends[0][1]]
(1, ((1, 0),), 'hi')
>>> full = steps.push(EMPTY, out.sends[0][1])
>>> steps.contents.values[full], steps.pop(full, 0)
((0,), (0, 0))
"""

from __future__ import annotations

from collections.abc import Hashable, Iterable
from fractions import Fraction
from typing import Any, NamedTuple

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
from protocol.network import Environment, Network, Order, Overflow
from protocol.slots import CRASHED, NOT_STARTED, NOT_STARTED_ID, RECEIVE, SENSE, START, TICK, UPDATE
from protocol.topology import Port

__all__ = ["LocalSteps", "StepOut", "Table"]


class Table:
    """Values interned to consecutive integers: ``values[i]`` is the value of index ``i``."""

    __slots__ = ("ids", "values")

    def __init__(self, reserved: Iterable[Hashable] = ()) -> None:
        self.values: list[Any] = list(reserved)
        self.ids: dict[Hashable, int] = {v: i for i, v in enumerate(self.values)}

    def id(self, value: Hashable) -> int:
        """The index of ``value``, interned now if it is new."""
        found = self.ids.get(value)
        if found is None:
            found = self.ids[value] = len(self.values)
            self.values.append(value)
        return found


class StepOut(NamedTuple):
    """One outcome of a memoised automaton step, in interned form."""

    probability: Fraction
    state: int
    """The index of the next local state."""
    sends: tuple[tuple[int, int], ...]
    """``(int(port), message index)`` of each send, in order."""
    effects: tuple[Effect, ...]
    """Every effect of the outcome, as the automaton gave it (sends included)."""


class LocalSteps:
    """The tables of one system and its memoised local pieces.

    Attributes
    ----------
    states, messages, contents
        Local states (``CRASHED`` and ``NOT_STARTED`` reserved at 0 and 1), messages, and
        channel contents (the empty channel reserved at ``EMPTY``). A channel's contents is a
        tuple of message indices, or of ``(message, age)`` pairs on a timed network.
    initial_id
        The index of the automaton's initial local state (what a module starts from).
    step_memo, pop_memo, push_memo, age_memo
        The memo tables behind `step`, `pop`, `push` and `aged` (read directly on hot paths).
    """

    def __init__(
        self, automaton: Automaton[Any], network: Network, environment: Environment
    ) -> None:
        self.automaton, self.network, self.environment = automaton, network, environment
        self.states = Table([CRASHED, NOT_STARTED])
        self.messages = Table()
        self.contents = Table([()])
        self.initial_id = self.states.id(automaton.initial())
        self.step_memo: dict[tuple[int, int, Any], tuple[StepOut, ...]] = {}
        self.pop_memo: dict[tuple[int, int], tuple[Any, int]] = {}
        self.push_memo: dict[tuple[int, int], int] = {}
        self.age_memo: dict[int, int] = {}
        self.reboot_memo: dict[int, int] = {}

    def rebooted(self, sid: int) -> int:
        """The state a module in state ``sid`` reboots from (`Automaton.reboot`); the initial
        state for one crashed or not started."""
        if sid <= NOT_STARTED_ID:
            return self.initial_id
        found = self.reboot_memo.get(sid)
        if found is None:
            kept = self.automaton.reboot(self.states.values[sid])
            found = self.reboot_memo[sid] = self.states.id(kept)
        return found

    def step(self, sid: int, kind: int, arg: Any = None) -> tuple[StepOut, ...]:
        """The outcomes of event ``kind`` (a `protocol.slots` code) with ``arg`` on local
        state ``sid``: ``RECEIVE`` takes ``(int(port), message index)``, ``SENSE`` a reading
        index, ``COMMAND`` a command index, ``UPDATE`` a ``(layer, value)`` pair, and ``TICK``
        a reading index to sense first (``Sense`` then ``Tick`` as one step) or None."""
        memo_key = (sid, kind, arg)
        found = self.step_memo.get(memo_key)
        if found is not None:
            return found
        automaton = self.automaton
        state = self.states.values[sid]
        if kind == TICK and arg is not None:
            outcomes = self._sensed_tick(state, arg)
        else:
            event = self._event(kind, arg)
            outcomes = automaton.step(state, event)
            check_outcomes(outcomes, where=f"{automaton.name}.step(..., {event!r})")
        declared = automaton.sends_on
        if declared is not None:
            for o in outcomes:
                for e in o.effects:
                    if isinstance(e, Send) and e.port not in declared:
                        raise AutomatonError(
                            f"{automaton.name} sends on {e.port} but declares "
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
        self.step_memo[memo_key] = found
        return found

    def _sensed_tick(self, state: Hashable, reading: int) -> tuple[Outcome[Any], ...]:
        """``Sense(readings[reading])`` then ``Tick``, as one step (outcomes multiplied)."""
        automaton = self.automaton
        sense = SenseEvent(self.environment.readings[reading])
        first = automaton.step(state, sense)
        check_outcomes(first, where=f"{automaton.name}.step(..., {sense!r})")
        out: dict[tuple[Hashable, tuple[Effect, ...]], Fraction] = {}
        for a in first:
            second = automaton.step(a.state, TickEvent())
            check_outcomes(second, where=f"{automaton.name}.step(..., Tick())")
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

    def pop(self, cid: int, index: int) -> tuple[Any, int]:
        """Entry ``index`` of channel contents ``cid``, and the contents without it."""
        found = self.pop_memo.get((cid, index))
        if found is None:
            content = self.contents.values[cid]
            rest = content[:index] + content[index + 1 :]
            found = self.pop_memo[(cid, index)] = (content[index], self.contents.id(rest))
        return found

    def push(self, cid: int, mid: int) -> int:
        """The channel after appending message ``mid``: -1 on overflow-fail, same id on drop."""
        found = self.push_memo.get((cid, mid))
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
            self.push_memo[(cid, mid)] = found
        return found

    def aged(self, cid: int) -> int:
        """The channel one tick later, or -1 when a message there has reached the deadline
        (timed networks only)."""
        found = self.age_memo.get(cid)
        if found is None:
            content = self.contents.values[cid]
            deadline = self.network.deadline
            assert deadline is not None
            if any(age >= deadline for _, age in content):
                found = -1
            else:
                found = self.contents.id(tuple((m, age + 1) for m, age in content))
            self.age_memo[cid] = found
        return found
