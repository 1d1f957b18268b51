"""Loop detection by the NOTALOOP hormone (section 3 and Table 2 of the paper), as an automaton.

Each module learns its connection type (FT, BK, FT&BK or none) from the layer below: the
Adaptive Communication protocol (`protocol.ac`), or an oracle in the checker's fast models.
Then it follows Table 2 and the text of section 3:

- a **BK**-only module sends ``(NOTALOOP, ranNum)`` out of its BACK port every ``G`` ticks,
  the number drawn from ``range(R)`` as a weighted outcome (uniform);
- an **FT&BK** module receiving NOTALOOP resets ``notInLoopTimeout``, sets ``isInLoop =
  false`` and forwards the hormone;
- an **FT**-only module drops it (and, as every connection type does, sets ``isInLoop =
  false``);
- an FT&BK module that sees no NOTALOOP for ``T`` ticks sets ``isInLoop = true``;
- "the use of random number is to prevent looping of the hormone message upon the loop is
  completed": a module drops a hormone whose number it has *already sent*.

The reading implemented (each choice is a parameter, the paper's reading is the default):

- *already sent* remembers the last ``memory`` numbers this module sent, emitted or
  forwarded, whatever the port (the paper's reading: ``memory=1``, the last number). A
  forwarder that receives one of them ignores the hormone entirely: no forwarding, no reset,
  ``isInLoop`` untouched.
- *forward* sends the hormone out of the FRONT/BACK port opposite the one it came in on
  (`Forward.OPPOSITE`; from a side port, out of BACK). On every consistently oriented
  configuration that is out of BACK, the port a BK module emits from; `Forward.BACK` (always
  out of BACK) is the other literal reading; they differ only on mis-oriented links.
- *for T ticks*: ``notInLoopTimeout`` counts down on each tick while the module is FT&BK
  and is held at ``T`` while it is not (the countdown measures silence *as FT&BK*); when it
  reaches 0, ``isInLoop = true``.
- *every G ticks*: every module counts ticks modulo ``G`` from its start; a BK-only module
  emits on the ticks where the count returns to 0.
- ``isInLoop`` changes only by the two rules above (the paper says nothing else); a module
  that stops being FT&BK keeps its flag unless ``clear_off_loop`` (a fix, see
  ``docs/findings.md``).
- the number is drawn uniformly from all ``R`` values; ``fresh=True`` (a fix) draws it from
  the values not among the last ``memory`` the module sent.

Examples
--------
A BK-only module emits on its G-th tick; an FT&BK module forwards what it has not sent:

>>> from protocol.automaton import Receive, Start, Tick, Update
>>> h = Hormone(period=2, timeout=4, numbers=2)
>>> s = h.step(h.initial(), Start())[0].state
>>> s = h.step(s, Update("oracle", ConnectionType.BK))[0].state
>>> s = h.step(s, Tick())[0].state
>>> [(str(o.probability), o.effects[0].msg) for o in h.step(s, Tick())]
[('1/2', NotALoop(number=0)), ('1/2', NotALoop(number=1))]
>>> f = h.step(h.initial(), Update("oracle", ConnectionType.FT_BK))[0].state
>>> h.describe(f)
'FT&BK t=4'
>>> f = h.step(f, Receive(Port.FRONT, NotALoop(1)))[0]
>>> f.effects, h.describe(f.state)
((Send(port=<Port.BACK: 1>, msg=NotALoop(number=1)),), 'FT&BK t=4 sent=1')
"""

from __future__ import annotations

import enum
from collections.abc import Hashable
from dataclasses import dataclass
from typing import NamedTuple

from protocol.automaton import (
    Automaton,
    Effect,
    Event,
    Outcomes,
    Receive,
    Send,
    Start,
    Tick,
    Update,
    stay,
    uniform,
)
from protocol.groundtruth import ConnectionType
from protocol.topology import Port

__all__ = [
    "Forward",
    "Hormone",
    "HormoneState",
    "NotALoop",
    "Reset",
    "type_of",
]


class Forward(enum.Enum):
    """Which port an FT&BK module forwards a NOTALOOP hormone out of."""

    OPPOSITE = "opposite"  # the FRONT/BACK port it did not arrive on (the paper's reading)
    BACK = "back"  # always BACK, where BK modules emit (the other literal reading)
    ARRIVAL = "arrival"  # back out of the port it came in on (a known bug)


class Reset(enum.Enum):
    """Which event resets ``notInLoopTimeout``."""

    RECEIPT = "receipt"  # receiving a NOTALOOP (Table 2)
    UPDATE = "update"  # a connection-type report from the layer below (a known bug)


@dataclass(frozen=True, slots=True)
class NotALoop:
    """The NOTALOOP hormone with its random number (0 when numbers are off)."""

    number: int

    def __repr__(self) -> str:
        return f"NotALoop(number={self.number})"


class HormoneState(NamedTuple):
    """One module's loop-detection state, with the paper's names."""

    kind: ConnectionType  # the connection type the layer below reports
    is_in_loop: bool
    not_in_loop_timeout: int  # ticks of silence as FT&BK left before isInLoop = true
    phase: int  # ticks since start, modulo the emission period G
    sent: tuple[int, ...] = ()  # numbers this module sent last, newest first


def type_of(value: Hashable) -> ConnectionType:
    """The connection type in a value published by the layer below.

    Accepts a `ConnectionType` (an oracle), a report with a ``kind`` (`protocol.ac.ACReport`)
    or a collection of connected ports.

    >>> type_of(frozenset({Port.FRONT, Port.LEFT}))
    <ConnectionType.FT: 'FT'>
    """
    if isinstance(value, ConnectionType):
        return value
    kind = getattr(value, "kind", None)
    if isinstance(kind, ConnectionType):
        return kind
    if isinstance(value, frozenset | set):
        return ConnectionType.of(front=Port.FRONT in value, back=Port.BACK in value)
    return ConnectionType.NONE


class Hormone(Automaton[HormoneState]):
    """The NOTALOOP loop detection of one module (Table 2, section 3).

    Parameters
    ----------
    period
        ``G``: a BK-only module emits a hormone every ``G`` ticks (at least 1).
    timeout
        ``T``: ticks of silence, as FT&BK, after which ``isInLoop = true`` (at least 1).
    numbers
        ``R``: the random number is drawn from ``range(R)``; None sends no number at all and
        forwards every hormone (a known bug: nothing stops a hormone circling a loop).
    memory
        How many of the numbers it sent last a module remembers as "already sent" (paper: 1).
    fresh
        Draw the number among the ``R`` values not remembered (a fix; needs ``R > memory``).
    clear_off_loop
        Set ``isInLoop = false`` whenever the module is not FT&BK (a fix).
    forward
        Where an FT&BK module forwards a hormone (see `Forward`).
    reset
        Which event resets the timeout (see `Reset`; `Reset.UPDATE` is a known bug).
    source
        The layer whose `Update` s carry the connection type (``"ac"`` in a stack, the
        checker's ``"oracle"``); ``None`` takes every `Update` as one (a hormone alone).
    """

    name = "hormone"

    def __init__(
        self,
        *,
        period: int,
        timeout: int,
        numbers: int | None,
        memory: int = 1,
        fresh: bool = False,
        clear_off_loop: bool = False,
        forward: Forward = Forward.OPPOSITE,
        reset: Reset = Reset.RECEIPT,
        source: str | None = None,
    ) -> None:
        if period < 1 or timeout < 1:
            raise ValueError(f"period G and timeout T must be >= 1, got G={period}, T={timeout}")
        if numbers is not None and numbers < 1:
            raise ValueError(f"the random number needs R >= 1 values, got {numbers}")
        if memory < 1:
            raise ValueError(f"a module remembers at least its last number, got memory={memory}")
        if fresh and (numbers is None or numbers <= memory):
            raise ValueError(f"fresh numbers need R > memory, got R={numbers}, memory={memory}")
        self.period, self.timeout, self.numbers = period, timeout, numbers
        self.memory, self.fresh, self.clear_off_loop = memory, fresh, clear_off_loop
        self.forward, self.reset, self.source = forward, reset, source
        if forward not in (Forward.ARRIVAL, Forward.OPPOSITE):
            self.sends_on = frozenset({Port.BACK})

    def initial(self) -> HormoneState:
        return HormoneState(ConnectionType.NONE, False, self.timeout, 0)

    def publish(self, state: HormoneState) -> Hashable:
        return state.is_in_loop

    def describe(self, state: HormoneState) -> str:
        flag = " IN-LOOP" if state.is_in_loop else ""
        sent = f" sent={','.join(map(str, state.sent))}" if state.sent else ""
        return f"{state.kind} t={state.not_in_loop_timeout}{sent}{flag}"

    def step(self, state: HormoneState, event: Event) -> Outcomes[HormoneState]:
        if isinstance(event, Tick):
            return self._tick(state)
        if isinstance(event, Receive):
            return self._receive(state, event)
        if isinstance(event, Update):
            if self.source is not None and event.layer != self.source:
                return stay(state)
            return stay(self._retype(state, type_of(event.value)))
        if isinstance(event, Start):
            return stay(self.initial())
        return stay(state)

    # -- rules ----------------------------------------------------------------------------
    def _retype(self, state: HormoneState, kind: ConnectionType) -> HormoneState:
        if kind is state.kind:
            return state
        timeout = state.not_in_loop_timeout
        if kind is not ConnectionType.FT_BK or self.reset is Reset.UPDATE:
            timeout = self.timeout
        flag = state.is_in_loop and not (self.clear_off_loop and kind is not ConnectionType.FT_BK)
        return state._replace(kind=kind, not_in_loop_timeout=timeout, is_in_loop=flag)

    def _tick(self, state: HormoneState) -> Outcomes[HormoneState]:
        phase = (state.phase + 1) % self.period
        if state.kind is ConnectionType.FT_BK:
            left = max(0, state.not_in_loop_timeout - 1)
            flag = state.is_in_loop or left == 0
            return stay(state._replace(phase=phase, not_in_loop_timeout=left, is_in_loop=flag))
        ticked = state._replace(phase=phase)
        if state.kind is ConnectionType.BK and phase == 0:
            return self._emit(ticked)
        return stay(ticked)

    def _emit(self, state: HormoneState) -> Outcomes[HormoneState]:
        """Send (NOTALOOP, ranNum) out of BACK: one weighted outcome per number."""
        if self.numbers is None:
            return stay(state, Send(Port.BACK, NotALoop(0)))
        values = [v for v in range(self.numbers) if not (self.fresh and v in state.sent)]
        choices: list[tuple[HormoneState, tuple[Effect, ...]]] = [
            (self._remember(state, v), (Send(Port.BACK, NotALoop(v)),)) for v in values
        ]
        return uniform(choices)

    def _remember(self, state: HormoneState, number: int) -> HormoneState:
        if self.numbers is None:
            return state
        return state._replace(sent=(number, *state.sent)[: self.memory])

    def _receive(self, state: HormoneState, event: Receive) -> Outcomes[HormoneState]:
        msg = event.msg
        if not isinstance(msg, NotALoop):
            return stay(state)
        if state.kind is not ConnectionType.FT_BK:
            return stay(state._replace(is_in_loop=False))  # FT drops it; BK: n/a
        if self.numbers is not None and msg.number in state.sent:
            return stay(state)  # already sent: dropped, as if it never came
        timeout = self.timeout if self.reset is Reset.RECEIPT else state.not_in_loop_timeout
        new = self._remember(state, msg.number)._replace(
            is_in_loop=False, not_in_loop_timeout=timeout
        )
        return stay(new, Send(self._out_port(event.port), msg))

    def _out_port(self, arrival: Port) -> Port:
        if self.forward is Forward.ARRIVAL:
            return arrival
        if self.forward is Forward.OPPOSITE and arrival is Port.BACK:
            return Port.FRONT
        return Port.BACK
