"""Reading a `System`'s states for people: descriptions of actions and states, and effects.

Nothing here changes a state. `describe_action` and `describe_state` are the text of traces;
`explain` recovers the effects (sends, notes) a step produced, for message sequence charts.
What an action reads and writes, for partial-order reduction, is `protocol.checker.footprints`.
Each function takes what it reads of a system (`Narrated`), not the system class.
"""

from __future__ import annotations

from typing import Any, Protocol

from protocol.automaton import Effect
from protocol.checker.model import Action, Key
from protocol.interning import LocalSteps
from protocol.slots import COMMAND, NOT_STARTED_ID, RECEIVE, SENSE, START, TICK
from protocol.view import View
from protocol.wiring import Wired

__all__ = ["Narrated", "describe_action", "describe_state", "explain"]


class Narrated(Wired, Protocol):
    """What narration reads of a system (every `protocol.system.System` offers it)."""

    @property
    def steps(self) -> LocalSteps:
        """The interned tables and memoised local steps."""

    def decode(self, key: Key) -> list[int]:
        """The state vector of a key."""

    def view(self, key: Key) -> View:
        """What properties see of a state."""


def describe_action(system: Narrated, key: Key, action: Action) -> str:
    kind, a, b = action
    if kind in ("deliver", "drop", "dup"):
        msg = system.view(key).channel(a)[b]
        return f"{kind} {msg!r} {system.wiring.src[a]} -> {system.wiring.dst[a]}"
    if kind in ("attach", "detach"):
        return f"{kind} {system.wiring.links[a]}"
    if kind == "sense":
        return f"module {a} senses {system.environment.readings[b]!r}"
    if kind == "command":
        return f"command {system.environment.commands[b]!r} to " + (
            "all" if a < 0 else f"module {a}"
        )
    return f"{kind}" + (f" module {a}" if a >= 0 else "")


def describe_state(system: Narrated, key: Key) -> str:
    view = system.view(key)
    parts = [f"{m}: {_describe_module(system, view.vec[m])}" for m in range(system.n)]
    flight = [
        f"{system.wiring.src[ch]}->{system.wiring.dst[ch]} {list(view.channel(ch))}"
        for ch in range(system.channels)
        if view.vec[system.n + ch]
    ]
    return "; ".join(parts) + (" | in flight: " + ", ".join(flight) if flight else "")


def _describe_module(system: Narrated, sid: int) -> str:
    value = system.steps.states.values[sid]
    return repr(value) if sid <= NOT_STARTED_ID else system.automaton.describe(value)


def explain(system: Narrated, key: Key, action: Action, next_key: Key) -> list[tuple[int, Effect]]:
    """The effects (sends, notes, actuations) each module produced in this step, in order.

    Found by re-running the automaton on the events the action delivered and choosing the
    outcome that leads to ``next_key``'s local state (for traces and charts only).
    """
    if not isinstance(next_key, bytes):
        return []
    before, after = system.decode(key), system.decode(next_key)
    kind, a, b = action
    events: list[tuple[int, int, Any]] = []
    if kind == "deliver":
        dst = system.wiring.dst[a]
        entry = system.steps.contents.values[before[system.n + a]][b]
        mid = entry[0] if system.network.timed else entry
        if before[dst.module] == NOT_STARTED_ID:
            events.append((dst.module, START, None))
        events.append((dst.module, RECEIVE, (int(dst.port), mid)))
    elif kind == "tick":
        live = [m for m in range(system.n) if before[m] > NOT_STARTED_ID]
        sensed = system.layout.sensed(before)
        events += [(m, TICK, sensed) for m in ([a] if a >= 0 else live)]
    elif kind in ("start", "restart"):
        events.append((a, START, None))
    elif kind == "sense":
        events.append((a, SENSE, b))
    elif kind == "command":
        live = [m for m in range(system.n) if before[m] > NOT_STARTED_ID]
        events += [(m, COMMAND, b) for m in ([a] if a >= 0 else live)]
    out: list[tuple[int, Effect]] = []
    current = list(before)
    for m, ev, arg in events:
        sid = system.steps.initial_id if ev == START else current[m]
        outs = system.steps.step(sid, ev, arg)
        last = [e for e in events if e[0] == m][-1] == (m, ev, arg)
        pick = next((o for o in outs if not last or o.state == after[m]), outs[0])
        current[m] = pick.state
        out += [(m, e) for e in pick.effects]
    return out
