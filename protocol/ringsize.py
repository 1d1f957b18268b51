"""Itai–Rodeh ring size: each module estimates how many modules the anonymous loop has.

The paper sizes the rolling loop with "the asynchronous algorithm described in section 4.4.1"
of Itai and Rodeh [1]_ before any control runs (section 2; ``detectLoopSize()`` in
Pseudocode 1). Messages travel out of BACK into the next module's FRONT. As restated by
Fokkink [2]_: each module keeps an estimate ``est`` (initially 2) and an id drawn uniformly
from ``1..ids``, and sends ``(est, id, hop_count=1)``. On ``(est', id', h)``:

- ``est' < est``: purge it;
- ``est' > est``: if ``h < est'`` forward ``(est', id', h + 1)`` and adopt ``est'``; if
  ``h == est'`` adopt ``est' + 1``. Either way draw a fresh id and send ``(est, id, 1)``;
- ``est' == est``: forward while ``h < est``; at ``h == est`` an id other than its own means
  the ring is longer: adopt ``est + 1``, draw a fresh id and send; its own id: purge.

Invariants: ``hop_count <= est <= N`` for every message and module, and when no message is in
flight every estimate is equal. The final estimate can be too small (Monte Carlo): modules
``est`` apart that drew the same ids cannot tell the ring from a shorter one. And the
algorithm is only *message-terminating*: the ring goes quiet, but no module can know that it
did. A robot has to act on a size, so `RingSize` adds what the paper's robot must do and IR
cannot provide: after ``quiet`` ticks without a message a module *decides* (publishes) its
estimate. That is a timing assumption: it is only sound when messages arrive within a bound
(`protocol.network.Network` with a delivery deadline), and only for a long enough ``quiet``.

References
----------
.. [1] A. Itai, M. Rodeh, "Symmetry breaking in distributed networks", Information and
   Computation 88(1):60-87, 1990. doi:10.1016/0890-5401(90)90004-2
.. [2] W. Fokkink, *Distributed Algorithms: An Intuitive Approach*, 2nd ed., MIT Press, 2018.

Examples
--------
>>> from protocol.automaton import Receive, Start
>>> from protocol.topology import Port
>>> size = RingSize(ids=2)
>>> [size.describe(o.state) for o in size.step(size.initial(), Start())]
['est 2 id 1', 'est 2 id 2']
>>> mine = SizeState(est=2, ident=1)
>>> [size.describe(o.state) for o in size.step(mine, Receive(Port.FRONT, SizeMsg(2, 2, 2)))]
['est 3 id 1', 'est 3 id 2']
"""

from __future__ import annotations

from collections.abc import Hashable
from typing import NamedTuple

from protocol.automaton import (
    Automaton,
    AutomatonError,
    Event,
    Note,
    Outcome,
    Outcomes,
    Receive,
    Send,
    Start,
    Tick,
    stay,
    uniform,
)
from protocol.topology import Port

__all__ = ["INITIAL_ESTIMATE", "RingSize", "SizeMsg", "SizeState"]

INITIAL_ESTIMATE = 2
"""Every estimate starts at 2 (a ring has at least two modules)."""


class SizeMsg(NamedTuple):
    """A ring-size message: the sender's estimate, its id, and how far it has travelled."""

    est: int
    ident: int
    hop_count: int


class SizeState(NamedTuple):
    """A module's estimate and id; ``quiet`` ticks since a message; the size it decided on."""

    est: int = 0
    ident: int = 0
    quiet: int = 0
    decided: int | None = None


class RingSize(Automaton[SizeState]):
    """The Itai–Rodeh ring-size estimate, with an optional quiet-period decision.

    Parameters
    ----------
    ids
        Ids are drawn uniformly from ``1..ids`` (the paper's R).
    quiet
        Decide the current estimate after this many ticks without receiving a message
        (``None``: never decide, the pure message-terminating algorithm). A decided module
        keeps running the algorithm, so a premature decision stays observable.
    """

    name = "ringsize"
    sends_on = frozenset({Port.BACK})  # messages go round the ring one way

    def __init__(self, *, ids: int, quiet: int | None = None) -> None:
        if ids < 1:
            raise AutomatonError(f"ids are drawn from 1..ids, needs ids >= 1, got {ids}")
        if quiet is not None and quiet < 1:
            raise AutomatonError(f"the quiet period must be at least 1 tick, got {quiet}")
        self.ids, self.quiet = ids, quiet

    def initial(self) -> SizeState:
        return SizeState()

    def publish(self, state: SizeState) -> Hashable:
        """The decided size (None until the quiet period has passed)."""
        return state.decided

    def describe(self, state: SizeState) -> str:
        text = f"est {state.est} id {state.ident}"
        if self.quiet is not None:
            text += (
                f" quiet {state.quiet}" if state.decided is None else f" decided {state.decided}"
            )
        return text

    def step(self, state: SizeState, event: Event) -> Outcomes[SizeState]:
        if isinstance(event, Start):
            return self._restart(SizeState(), INITIAL_ESTIMATE)
        if isinstance(event, Tick):
            return self._tick(state)
        msg = front_message(event)
        if isinstance(msg, SizeMsg) and state.est:
            return self.receive(state._replace(quiet=0), msg)
        return stay(state)

    def _tick(self, state: SizeState) -> Outcomes[SizeState]:
        """Count a quiet tick; decide the estimate when the quiet period is over."""
        if self.quiet is None or state.decided is not None or not state.est:
            return stay(state)
        if state.quiet + 1 < self.quiet:
            return stay(state._replace(quiet=state.quiet + 1))
        return stay(state._replace(quiet=0, decided=state.est), Note("size", state.est))

    def _restart(self, state: SizeState, est: int) -> Outcomes[SizeState]:
        """Adopt ``est`` with a fresh id and announce it out of BACK."""
        return uniform(
            [
                (state._replace(est=est, ident=i), (Send(Port.BACK, SizeMsg(est, i, 1)),))
                for i in range(1, self.ids + 1)
            ]
        )

    def receive(self, state: SizeState, msg: SizeMsg) -> Outcomes[SizeState]:
        """React to ``msg`` arriving on FRONT (Fokkink's cases)."""
        if msg.est < state.est:
            return stay(state)
        if msg.est > state.est:
            if msg.hop_count < msg.est:
                forward = Send(Port.BACK, msg._replace(hop_count=msg.hop_count + 1))
                return _prefix(forward, self._restart(state, msg.est))
            return self._restart(state, msg.est + 1)
        if msg.hop_count < msg.est:
            return stay(state, Send(Port.BACK, msg._replace(hop_count=msg.hop_count + 1)))
        if msg.ident != state.ident:
            return self._restart(state, msg.est + 1)
        return stay(state)


def front_message(event: Event) -> Hashable | None:
    """The message of a `Receive` on FRONT (messages go out of BACK into FRONT), else None."""
    if isinstance(event, Receive) and event.port is Port.FRONT:
        msg: Hashable = event.msg
        return msg
    return None


def _prefix(effect: Send, outcomes: Outcomes[SizeState]) -> Outcomes[SizeState]:
    return tuple(Outcome(o.probability, o.state, (effect, *o.effects)) for o in outcomes)
