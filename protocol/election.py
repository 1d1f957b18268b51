"""Itai–Rodeh probabilistic leader election on the anonymous module ring (size known).

The paper elects a leader on the rolling loop "through probabilistic leader election" [1]_
before any recovery (section 4). Messages travel out of BACK into the next module's FRONT.
Every module runs `Election`; a module is ``ACTIVE`` (a candidate), ``PASSIVE`` (it only
relays), the ``LEADER``, or ``IDLE`` (it does not know the ring size yet: composition with
`protocol.ringsize`).

The algorithm, as restated by Fokkink [2]_ (section 10.2 of the 2nd edition). An active
module in round ``r`` with id ``i`` (drawn uniformly from ``1..ids``) sends
``(r, i, hop_count=1, clash=False)``. On receiving ``(r', i', h, b)`` it compares ``(r', i')``
with ``(r, i)`` lexicographically:

- larger: it becomes passive and forwards ``(r', i', h + 1, b)``;
- smaller: it purges the message;
- equal and ``h < N``: someone else has its id: it forwards ``(r', i', h + 1, True)``;
- equal and ``h == N``: its own message is back: with ``b`` set it starts round ``r + 1``
  with a fresh id, with ``b`` clear it is the leader.

Passive modules forward everything with ``h + 1``. With FIFO links round numbers can be left
out (``Rounds.NONE``: compare ids only); without FIFO that variant is known to be wrong.

Warning
-------
Where we differ from, or fill in, Fokkink's restatement:

- *Equal ids with* ``h != N`` forward with the bit set, including ``h > N``: the restatement
  only names ``h < N``. A message can go round more than once on non-FIFO links (its sender
  was made passive by an overtaking message); this keeps such messages finite.
- *The leader purges* every message it receives (the restatement stops at "becomes the
  leader"); stale messages then die at the leader instead of circling passive modules.
- With ``Rounds.NONE`` the round counter is dropped (the variant is finite-state), unless
  ``count_rounds`` keeps it as local bookkeeping for counting rounds: it is then never sent
  nor compared, so the protocol's behaviour does not change.
- ``max_rounds`` caps the rounds for analysis: a module that would start round
  ``max_rounds`` stops instead (``GAVE_UP``), so "elected within L rounds" is a plain
  reachability question. ``None`` (default) is the protocol itself.

References
----------
.. [1] A. Itai, M. Rodeh, "Symmetry breaking in distributed networks", Information and
   Computation 88(1):60-87, 1990. doi:10.1016/0890-5401(90)90004-2
.. [2] W. Fokkink, *Distributed Algorithms: An Intuitive Approach*, 2nd ed., MIT Press, 2018.

Examples
--------
On a ring of 2 with ids from 1..2, module 0 starts with id 1 or 2:

>>> from protocol.automaton import Start
>>> outcomes = Election(size=2).step(Election(size=2).initial(), Start())
>>> [(str(o.probability), Election(size=2).describe(o.state)) for o in outcomes]
[('1/2', 'active r0 id1'), ('1/2', 'active r0 id2')]
"""

from __future__ import annotations

import enum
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
    Update,
    stay,
    uniform,
)
from protocol.topology import Port

__all__ = ["Election", "ElectionMsg", "ElectionState", "Rounds", "Status", "front_message"]


def front_message(event: Event) -> Hashable | None:
    """The message of a `Receive` on FRONT (messages go out of BACK into FRONT), else None."""
    if isinstance(event, Receive) and event.port is Port.FRONT:
        return event.msg
    return None


class Status(enum.IntEnum):
    """What a module is in the election."""

    IDLE = 0
    ACTIVE = 1
    PASSIVE = 2
    LEADER = 3
    GAVE_UP = 4


class Rounds(enum.Enum):
    """Whether messages carry round numbers (Itai–Rodeh) or not (valid on FIFO links only)."""

    NUMBERS = "numbers"
    NONE = "none"


class ElectionMsg(NamedTuple):
    """An election message: round (0 when rounds are not sent), id, hop count, clash bit."""

    round: int
    ident: int
    hop_count: int
    clash: bool


class ElectionState(NamedTuple):
    """A module's election state; passive modules forget round and id (they need neither)."""

    status: Status
    round: int = 0
    ident: int = 0
    size: int = 0
    pending: tuple[ElectionMsg, ...] = ()

    @property
    def is_leader(self) -> bool:
        return self.status is Status.LEADER


class Election(Automaton[ElectionState]):
    """Itai–Rodeh leader election on a directed ring of known size.

    Parameters
    ----------
    size
        The ring size N the module believes in; ``None`` to learn it from a lower layer of a
        `protocol.automaton.Stack` (the first integer it publishes, see ``size_layer``). A
        learned size that is withdrawn (the layer publishes ``None`` again: the loop opened)
        returns the module to ``IDLE``, ready for the next ring.
    ids
        Ids are drawn uniformly from ``1..ids`` each round; ``None`` means ``1..N``.
    rounds
        `Rounds.NUMBERS` (the algorithm) or `Rounds.NONE` (the FIFO variant).
    max_rounds
        Analysis cap: a module that would start this round gives up instead.
    count_rounds
        With `Rounds.NONE`, keep the (unsent) round counter anyway, for analysis.
    size_layer
        The layer whose published integer is the ring size when ``size`` is None.
    hop_limit
        Hop counts saturate here (``None``: they grow without bound). Rules only compare a
        hop count with the circuit N, so any limit above N + 1 changes nothing but keeps a
        message that circles a ring of the wrong size for ever finite (the role of the hop
        clamp of `specs.election.election_abstraction`, here in the module's own counter).
    """

    name = "election"
    sends_on = frozenset({Port.BACK})  # messages go round the ring one way

    def __init__(
        self,
        *,
        size: int | None = None,
        ids: int | None = None,
        rounds: Rounds = Rounds.NUMBERS,
        max_rounds: int | None = None,
        count_rounds: bool = False,
        size_layer: str = "ringsize",
        hop_limit: int | None = None,
    ) -> None:
        if size is not None and size < 1:
            raise AutomatonError(f"a ring has at least 1 module, got size {size}")
        if ids is not None and ids < 1:
            raise AutomatonError(f"ids are drawn from 1..ids, needs ids >= 1, got {ids}")
        if max_rounds is not None and max_rounds < 1:
            raise AutomatonError(f"max_rounds must be at least 1, got {max_rounds}")
        self.size, self.ids, self.rounds = size, ids, rounds
        self.max_rounds, self.size_layer, self.hop_limit = max_rounds, size_layer, hop_limit
        self.count_rounds = rounds is Rounds.NUMBERS or count_rounds or max_rounds is not None

    # -- hooks a known-buggy variant overrides (specs.election_variants) --------------------
    def circuit(self, state: ElectionState) -> int:
        """The hop count at which a message is back at its sender: the ring size."""
        return state.size

    def clash_bit(self, message: ElectionMsg) -> bool:
        """The bit a module with the same id puts on the message it forwards."""
        return True

    def _next_hop(self, msg: ElectionMsg) -> int:
        hop = msg.hop_count + 1
        return hop if self.hop_limit is None else min(hop, self.hop_limit)

    # -- the protocol ------------------------------------------------------------------------
    def initial(self) -> ElectionState:
        return ElectionState(Status.IDLE)

    def publish(self, state: ElectionState) -> Hashable:
        return state.status

    def describe(self, state: ElectionState) -> str:
        if state.status is Status.ACTIVE:
            return f"active r{state.round} id{state.ident}"
        if state.status is Status.IDLE and state.pending:
            return f"idle ({len(state.pending)} pending)"
        if state.status is Status.LEADER:
            return f"LEADER r{state.round}"
        return state.status.name.lower().replace("_", " ")

    def step(self, state: ElectionState, event: Event) -> Outcomes[ElectionState]:
        if state.status is Status.IDLE:
            return self._idle(state, event)
        if (
            isinstance(event, Update)
            and self.size is None
            and event.layer == self.size_layer
            and event.value is None
        ):
            return stay(ElectionState(Status.IDLE))  # the size is withdrawn: the ring is gone
        msg = front_message(event)
        if isinstance(msg, ElectionMsg):
            return self.receive(state, msg)
        return stay(state)

    def _idle(self, state: ElectionState, event: Event) -> Outcomes[ElectionState]:
        if isinstance(event, Start) and self.size is not None:
            return self._begin(self.size, ())
        if (
            isinstance(event, Update)
            and self.size is None
            and event.layer == self.size_layer
            and isinstance(event.value, int)
            and not isinstance(event.value, bool)
            and event.value >= 1
        ):
            return self._begin(event.value, state.pending)
        if isinstance(event, Receive) and isinstance(event.msg, ElectionMsg):
            # The size is not known yet: keep the message until it is.
            return stay(state._replace(pending=(*state.pending, event.msg)))
        return stay(state)

    def _begin(self, size: int, pending: tuple[ElectionMsg, ...]) -> Outcomes[ElectionState]:
        """Start round 0 with a fresh id, then handle messages that arrived before the size."""
        outcomes = self._draw(ElectionState(Status.ACTIVE, 0, 0, size), 0)
        for msg in pending:
            outcomes = tuple(
                Outcome(o.probability * p.probability, p.state, o.effects + p.effects)
                for o in outcomes
                for p in self.receive(o.state, msg)
            )
        return outcomes

    def _draw(self, state: ElectionState, rnd: int) -> Outcomes[ElectionState]:
        """Round ``rnd`` with a uniformly drawn id, announced by a message out of BACK."""
        if self.max_rounds is not None and rnd >= self.max_rounds:
            return stay(ElectionState(Status.GAVE_UP, rnd, 0, state.size), Note("gave-up", rnd))
        ids = self.ids if self.ids is not None else state.size
        sent = rnd if self.rounds is Rounds.NUMBERS else 0
        rnd = rnd if self.count_rounds else 0
        return uniform(
            [
                (
                    state._replace(round=rnd, ident=i, pending=()),
                    (Send(Port.BACK, ElectionMsg(sent, i, 1, False)),),
                )
                for i in range(1, ids + 1)
            ]
        )

    def receive(self, state: ElectionState, msg: ElectionMsg) -> Outcomes[ElectionState]:
        """React to ``msg`` arriving on FRONT (Fokkink's five cases, plus relaying)."""
        if state.status is not Status.ACTIVE:
            if state.status is Status.PASSIVE:
                return stay(state, Send(Port.BACK, msg._replace(hop_count=self._next_hop(msg))))
            return stay(state)  # the leader, or a module that gave up: purge
        mine = (state.round, state.ident) if self.rounds is Rounds.NUMBERS else (0, state.ident)
        theirs = (msg.round, msg.ident)
        if theirs > mine:
            passive = ElectionState(Status.PASSIVE, size=state.size)
            return stay(passive, Send(Port.BACK, msg._replace(hop_count=self._next_hop(msg))))
        if theirs < mine:
            return stay(state)
        if msg.hop_count != self.circuit(state):
            forwarded = msg._replace(hop_count=self._next_hop(msg), clash=self.clash_bit(msg))
            return stay(state, Send(Port.BACK, forwarded))
        if msg.clash:
            return self._draw(state, state.round + 1)
        return stay(ElectionState(Status.LEADER, state.round, 0, state.size), Note("leader"))
