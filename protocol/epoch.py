"""Membership epochs: a change of the loop starts a new run of ring size and election.

Itai and Rodeh's algorithms run once: a module that reboots reruns ring size on its own
while the others have decided and go quiet, and learns N = 2; a rebooted leader is never
replaced (``docs/findings.md``, *The module program*). The fault-tolerant program numbers the
runs. Every module keeps an *epoch*: the number of the run of ring size and election it takes
part in, unknown (``-1``) after power-up or a reboot. Messages of ring size, election and
recovery carry it (`Epoched`), and a module ignores the messages of any other run.

Rules (`Epochs`, the layer ``epoch``; its messages go out of BACK into the next FRONT):

- *A loop closes* (``Update("hormone", True)``): a module that knows its epoch ``e`` starts
  run ``e + 1`` and announces it (`Announce`); one that does not asks to be let in
  (`Rejoin`), again every ``retry`` ticks until it has an epoch.
- *An announcement* ``Announce(f)`` newer than the module's epoch: it takes ``f`` and passes
  the announcement on (it also wakes a module whose loop detection lags, as a message wakes
  a non-initiator in Itai-Rodeh). An older or equal one is dropped.
- *A rejoin*: a module that knows its epoch ``e`` starts run ``e + 1`` and announces it; one
  that does not starts run 0 (every module has just powered up).
- *The loop opens* (``Update("hormone", False)``): the module leaves the run, keeping its
  epoch for the next.

The layer publishes the epoch while the module is in a loop (None otherwise): `Epoched` runs
ring size on it (a new epoch restarts it, None stops it), starts election afresh on a new
epoch, and stamps and filters the messages of recovery, whose progress
(`protocol.recovery.Recovery` ``persist``) outlives an epoch. On FIFO links an announcement
reaches each module before the messages of the run it announces, which come the same way.

What it does not do: a message of the run lost on the way, or an announcement lost, is not
repaired within the run (the next change of the loop, or a reboot, starts another).

Examples
--------
>>> from protocol.automaton import Receive, Tick, Update
>>> from protocol.topology import Port
>>> e = Epochs(retry=3)
>>> s = e.step(e.initial(), Update("hormone", True))[0]
>>> s.effects, e.publish(s.state)
((Send(port=<Port.BACK: 1>, msg=Rejoin),), None)
>>> t = e.step(s.state, Receive(Port.FRONT, Announce(4)))[0]
>>> t.effects[1:], e.publish(t.state)
((Send(port=<Port.BACK: 1>, msg=Announce(4)),), 4)
>>> e.step(t.state, Receive(Port.FRONT, Rejoin()))[0].effects[1:]
(Send(port=<Port.BACK: 1>, msg=Announce(5)),)
"""

from __future__ import annotations

from collections.abc import Hashable
from dataclasses import dataclass
from typing import Any, NamedTuple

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
    Update,
    stay,
)
from protocol.topology import Port

__all__ = ["Announce", "EpochState", "Epoched", "Epochs", "Rejoin", "Stamped"]

UNKNOWN = -1
"""The epoch of a module that has just powered up or rebooted."""


@dataclass(frozen=True, slots=True)
class Announce:
    """A run of ring size and election has started: its epoch."""

    epoch: int

    def __repr__(self) -> str:
        return f"Announce({self.epoch})"


@dataclass(frozen=True, slots=True)
class Rejoin:
    """A module without an epoch asks to be let into the loop's runs."""

    def __repr__(self) -> str:
        return "Rejoin"


@dataclass(frozen=True, slots=True)
class Stamped:
    """A message of an epoched layer, with the epoch of the run it belongs to."""

    epoch: int
    msg: Hashable

    def __repr__(self) -> str:
        return f"{self.msg!r}@{self.epoch}"


class EpochState(NamedTuple):
    """The module's epoch (-1: unknown), whether it is in a loop, ticks to its next rejoin."""

    epoch: int = UNKNOWN
    in_loop: bool = False
    wait: int = 0


class Epochs(Automaton[EpochState]):
    """The epoch layer (see the module docstring).

    Parameters
    ----------
    retry
        Ticks between two `Rejoin` messages of a module without an epoch (at least 1).
    gate
        The layer whose published truth value says the module is in a loop.
    """

    name = "epoch"
    sends_on = frozenset({Port.BACK})

    def __init__(self, *, retry: int, gate: str = "hormone") -> None:
        if retry < 1:
            raise AutomatonError(f"the rejoin period must be at least 1 tick, got {retry}")
        self.retry, self.gate = retry, gate

    def initial(self) -> EpochState:
        return EpochState()

    def publish(self, state: EpochState) -> Hashable:
        """The epoch of the run the module is in, None while it is in none."""
        return state.epoch if state.in_loop and state.epoch != UNKNOWN else None

    def describe(self, state: EpochState) -> str:
        known = "?" if state.epoch == UNKNOWN else str(state.epoch)
        return f"epoch {known}" + ("" if state.in_loop else " (off)")

    def step(self, state: EpochState, event: Event) -> Outcomes[EpochState]:
        if isinstance(event, Start):
            return stay(self.initial())
        if isinstance(event, Update) and event.layer == self.gate:
            if event.value and not state.in_loop:
                return self._closed(state._replace(in_loop=True))
            if not event.value and state.in_loop:
                return stay(state._replace(in_loop=False, wait=0))
            return stay(state)
        if isinstance(event, Receive) and event.port is Port.FRONT:
            if isinstance(event.msg, Announce):
                return self._announced(state, event.msg.epoch)
            if isinstance(event.msg, Rejoin):
                return self._bump(state._replace(in_loop=True))
            return stay(state)
        if isinstance(event, Tick) and state.in_loop and state.epoch == UNKNOWN:
            if state.wait > 1:
                return stay(state._replace(wait=state.wait - 1))
            return stay(state._replace(wait=self.retry), Send(Port.BACK, Rejoin()))
        return stay(state)

    def _closed(self, state: EpochState) -> Outcomes[EpochState]:
        """The module finds itself in a loop: a new run, or a request to be let in."""
        if state.epoch == UNKNOWN:
            return stay(state._replace(wait=self.retry), Send(Port.BACK, Rejoin()))
        return self._bump(state)

    def _bump(self, state: EpochState) -> Outcomes[EpochState]:
        """Start the next run (run 0 if the module knows none) and announce it."""
        epoch = state.epoch + 1
        new = state._replace(epoch=epoch, wait=0)
        return stay(new, Note("epoch", epoch), Send(Port.BACK, Announce(epoch)))

    def _announced(self, state: EpochState, epoch: int) -> Outcomes[EpochState]:
        if epoch <= state.epoch:
            return stay(state)
        new = state._replace(epoch=epoch, in_loop=True, wait=0)
        return stay(new, Note("epoch", epoch), Send(Port.BACK, Announce(epoch)))


EpochedState = tuple[int | None, Hashable]
"""The epoch the layer runs in (None: none), and the inner protocol's state."""


class Epoched(Automaton[EpochedState]):
    """``inner`` run inside the epochs that layer ``source`` publishes.

    Its messages leave stamped with the current epoch (`Stamped`); a received message is
    handed on only if it carries the current epoch. On a new epoch:

    - ``restart="gate"`` (ring size): the inner protocol starts afresh; with no epoch it
      stops (publishing its initial value), as `protocol.layers.Gated` does;
    - ``restart="fresh"`` (election): it is set back to its initial state, waiting for the
      inputs of the new run;
    - ``restart="keep"`` (recovery): nothing changes but the stamp (its own rules suspend
      and resume the sequence as the inputs come and go).

    A reboot keeps what the inner protocol keeps (`Automaton.reboot`) and no epoch.
    """

    RESTARTS = ("gate", "fresh", "keep")

    def __init__(self, inner: Automaton[Any], *, source: str = "epoch", restart: str) -> None:
        if restart not in self.RESTARTS:
            raise AutomatonError(f"restart must be one of {self.RESTARTS}, got {restart!r}")
        self.inner, self.source, self.restart = inner, source, restart
        self.name = inner.name
        self.sends_on = inner.sends_on

    def initial(self) -> EpochedState:
        return (None, self.inner.initial())

    def reboot(self, state: EpochedState) -> EpochedState:
        return (None, self.inner.reboot(state[1]))

    def publish(self, state: EpochedState) -> Hashable:
        if self.restart == "gate" and state[0] is None:
            return self.inner.publish(self.inner.initial())
        return self.inner.publish(state[1])

    def describe(self, state: EpochedState) -> str:
        if self.restart == "gate" and state[0] is None:
            return "closed"
        return f"{self.inner.describe(state[1])} @{'-' if state[0] is None else state[0]}"

    def step(self, state: EpochedState, event: Event) -> Outcomes[EpochedState]:
        epoch, inner = state
        if isinstance(event, Update) and event.layer == self.source:
            value = event.value if isinstance(event.value, int) else None
            return self._new_epoch(state, value) if value != epoch else stay(state)
        if isinstance(event, Start):
            if self.restart == "gate":
                return stay((None, self.inner.initial()))
            return self._wrap(None, self.inner.step(inner, event))
        if isinstance(event, Receive):
            msg = event.msg
            if not isinstance(msg, Stamped) or epoch is None or msg.epoch != epoch:
                return stay(state)  # another run's message (or none while out of every run)
            return self._wrap(epoch, self.inner.step(inner, Receive(event.port, msg.msg)))
        if self.restart == "gate" and epoch is None:
            return stay(state)
        return self._wrap(epoch, self.inner.step(inner, event))

    def _new_epoch(self, state: EpochedState, epoch: int | None) -> Outcomes[EpochedState]:
        if self.restart == "keep":
            return stay((epoch, state[1]))
        if self.restart == "fresh" or epoch is None:  # a gate with no epoch: closed
            return stay((epoch, self.inner.initial()))
        return self._wrap(epoch, self.inner.step(self.inner.initial(), Start()))

    def _wrap(self, epoch: int | None, outcomes: Outcomes[Any]) -> Outcomes[EpochedState]:
        stamp = -1 if epoch is None else epoch
        return tuple(
            Outcome(
                o.probability,
                (epoch, o.state),
                tuple(
                    Send(e.port, Stamped(stamp, e.msg)) if isinstance(e, Send) else e
                    for e in o.effects
                ),
            )
            for o in outcomes
        )
