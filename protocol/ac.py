"""Adaptive Communication (AC): each module learns which of its six ports are connected.

Section 3 of the paper (after Shen et al.'s hormone-inspired AC): "each module discovers its
connection type using AC protocol by listening to probe messages periodically sent from
neighboring modules". Every module sends a `Probe` on each of its six ports every ``P`` ticks
(the first at start); a port counts as connected while a probe arrived on it within the last
``W`` ticks. The connection type follows from FRONT and BACK (`ConnectionType`); the side ports
are tracked too. A removed link is noticed when its probes stop.

State: for each port, the ticks since the last probe arrived there, saturated at ``W + 1``
("silent"); and the ticks since start modulo ``P``. The value published to the layers above (a
`protocol.automaton.Stack`) is an `ACReport`: the connected ports and the connection type.

With ``oriented=True`` (a proposed fix, not the paper) each probe carries the port it leaves
from, each module remembers which port it heard on each of its own, and the connection type
counts FRONT only when it meets a BACK and BACK only when it meets a FRONT: a FRONT-FRONT or
BACK-BACK link does not make a module part of a track.

With a delivery deadline ``D``, probes on a link arrive at most ``P + D`` ticks apart, so
``W >= P + D`` means a present link is never reported missing; a removed link is reported
missing at most ``W + 1`` ticks after its last probe arrived.

Hysteresis (``confirm=k``, a fix for lossy links and chattering contacts, not the paper): a
port that reads missing reads connected again only once ``k`` probes have arrived on it, each
within ``W`` ticks of the one before. The miss side stays ``W``: a connected port reads
missing after ``W + 1`` silent ticks, whatever ``k``. So a new link is reported at most
``k·P + D`` ticks after it is made (`protocol.bounds.ac_lag`); a stray probe through a
bouncing contact is not a link. The state adds, per port, how many probes of such a streak
have arrived (``0 .. k - 1``, 0 when connected or silent); with ``k = 1`` it stays 0, so the
default AC explores exactly the states it always did.

Examples
--------
>>> from protocol.automaton import Receive, Start, Tick
>>> ac = AdaptiveCommunication(period=2, window=3)
>>> first = ac.step(ac.initial(), Start())[0]
>>> len(first.effects), ac.describe(first.state)
(6, 'none')
>>> s = ac.step(first.state, Receive(Port.BACK, Probe(None)))[0].state
>>> ac.connection_type(s), ac.describe(s)
(<ConnectionType.BK: 'BK'>, 'BK')
>>> for _ in range(4):
...     s = ac.step(s, Tick())[0].state
>>> ac.connection_type(s)
<ConnectionType.NONE: 'none'>

With ``confirm=2`` one probe is not enough, two within the window are:

>>> ac = AdaptiveCommunication(period=1, window=2, confirm=2)
>>> s = ac.step(ac.initial(), Receive(Port.FRONT, Probe(None)))[0].state
>>> ac.connected_ports(s), s.pending[Port.FRONT]
(frozenset(), 1)
>>> s = ac.step(ac.step(s, Tick())[0].state, Receive(Port.FRONT, Probe(None)))[0].state
>>> sorted(ac.connected_ports(s)), s.pending[Port.FRONT]
([<Port.FRONT: 0>], 0)
"""

from __future__ import annotations

from collections.abc import Hashable
from dataclasses import dataclass
from typing import NamedTuple

from protocol.automaton import Automaton, Event, Outcomes, Receive, Send, Start, Tick, stay
from protocol.groundtruth import ConnectionType
from protocol.topology import ALL_PORTS, SIDE_PORTS, Port

__all__ = ["ACReport", "ACState", "AdaptiveCommunication", "Probe"]

Six = tuple[int, int, int, int, int, int]


@dataclass(frozen=True, slots=True)
class Probe:
    """The AC probe: anonymous; with the orientation fix it names the port it leaves from."""

    port: Port | None

    def __repr__(self) -> str:
        return "Probe" if self.port is None else f"Probe({self.port.short})"


class ACState(NamedTuple):
    """Ticks since the last probe on each port (FRONT..DOWN, saturated), and the probe phase.

    ``peer[p]`` is the port the last probe on ``p`` left from (-1: unknown; oriented AC only).
    ``pending[p]`` counts the probes of a streak not yet confirmed (``confirm > 1`` only):
    ``p`` reads connected when it was heard within the window and ``pending[p] == 0``.
    """

    heard: Six
    phase: int
    peer: Six = (-1, -1, -1, -1, -1, -1)
    pending: Six = (0, 0, 0, 0, 0, 0)


class ACReport(NamedTuple):
    """What AC publishes to the layers above: connected ports and the connection type."""

    ports: frozenset[Port]
    kind: ConnectionType


class AdaptiveCommunication(Automaton[ACState]):
    """Probes on all six ports every ``period`` ticks; a port is connected while heard.

    Parameters
    ----------
    period
        ``P``: ticks between two probes on each port (at least 1).
    window
        ``W``: a port counts as connected while a probe arrived within the last ``W`` ticks
        (at least 0).
    oriented
        Probes name their port and FT/BK count only FRONT-BACK links (a fix; see above).
    confirm
        ``k``: probes needed, each within ``W`` ticks of the last, before a port that reads
        missing reads connected again (at least 1; 1 is the paper's AC).
    """

    name = "ac"

    def __init__(
        self, *, period: int, window: int, oriented: bool = False, confirm: int = 1
    ) -> None:
        if period < 1 or window < 0 or confirm < 1:
            raise ValueError(
                f"AC needs P >= 1, W >= 0 and k >= 1, got P={period}, W={window}, k={confirm}"
            )
        self.period, self.window, self.oriented = period, window, oriented
        self.confirm = confirm
        self._silent = window + 1
        self._probes = tuple(Send(p, Probe(p if oriented else None)) for p in ALL_PORTS)

    def initial(self) -> ACState:
        s = self._silent
        return ACState((s, s, s, s, s, s), 0)

    def is_connected(self, state: ACState, port: Port) -> bool:
        """Whether ``port`` reads connected: heard within the window, its streak confirmed."""
        return state.heard[port] <= self.window and not state.pending[port]

    def connected_ports(self, state: ACState) -> frozenset[Port]:
        """The ports on which a probe arrived within the window (and, with ``confirm > 1``,
        whose streak of probes is confirmed)."""
        return frozenset(p for p in ALL_PORTS if self.is_connected(state, p))

    def connection_type(self, state: ACState) -> ConnectionType:
        """FT, BK, FT&BK or none, from FRONT and BACK (only FRONT-BACK links when oriented)."""
        peer = state.peer
        front, back = self.is_connected(state, Port.FRONT), self.is_connected(state, Port.BACK)
        if self.oriented:
            front = front and peer[Port.FRONT] == Port.BACK
            back = back and peer[Port.BACK] == Port.FRONT
        return ConnectionType.of(front=front, back=back)

    def side_ports(self, state: ACState) -> frozenset[Port]:
        """The connected side ports (LEFT, RIGHT, UP, DOWN)."""
        return self.connected_ports(state) & frozenset(SIDE_PORTS)

    def publish(self, state: ACState) -> Hashable:
        return ACReport(self.connected_ports(state), self.connection_type(state))

    def describe(self, state: ACState) -> str:
        sides = "".join(p.short for p in sorted(self.side_ports(state)))
        return str(self.connection_type(state)) + (f"+{sides}" if sides else "")

    def step(self, state: ACState, event: Event) -> Outcomes[ACState]:
        if isinstance(event, Start):
            return stay(self.initial(), *self._probes)
        if isinstance(event, Receive):
            if not isinstance(event.msg, Probe):
                return stay(state)
            port = event.port
            heard = list(state.heard)
            pending = state.pending
            if self.confirm > 1:
                # a streak starts on a silent port, grows while each probe comes within the
                # window of the last, and is confirmed (0) at its k-th probe
                was = pending[port] if heard[port] <= self.window else 0
                streak = was + 1 if was or heard[port] > self.window else 0
                counts = list(pending)
                counts[port] = 0 if streak >= self.confirm else streak
                pending = _six(counts)
            heard[port] = 0
            peer = state.peer
            if self.oriented and event.msg.port is not None:
                changed = list(peer)
                changed[port] = int(event.msg.port)
                peer = _six(changed)
            return stay(ACState(_six(heard), state.phase, peer, pending))
        if isinstance(event, Tick):
            silent = self._silent
            aged = _six([min(silent, h + 1) for h in state.heard])
            pending = state.pending
            if self.confirm > 1 and any(pending):
                # a streak broken by a silence longer than the window starts over
                pending = _six(
                    [0 if a >= silent else c for a, c in zip(aged, pending, strict=True)]
                )
            phase = (state.phase + 1) % self.period
            probes = self._probes if phase == 0 else ()
            return stay(ACState(aged, phase, state.peer, pending), *probes)
        return stay(state)


def _six(values: list[int]) -> Six:
    a, b, c, d, e, f = values
    return (a, b, c, d, e, f)
