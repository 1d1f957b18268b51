"""The footprint vocabulary of partial-order reduction: what each transition reads and writes.

A *transition* (`transition_of`) is an action without its message index or reading: the
deliveries of one channel, one module's tick, a crash of a module... Its `Footprint` is the
set of *tokens* (pieces of a global state) it reads and writes, over every state where it is
taken; its *guard* the tokens whose writers may enable it. A `Vocabulary` holds both for every
transition of a model; `protocol.checker.por.PartialOrder` builds stubborn sets from it.

`system_vocabulary` is the vocabulary of a plain `protocol.system.System`, computed from its
wiring alone (`protocol.wiring.Wired`): this module does not import the system, which asks it
for its own footprints (`System.por_vocabulary`).

Examples
--------
Two modules on a link: a delivery to module 1 writes module 1's state and the tails of the
channels it may send into; it is independent of module 0's tick, which writes neither:

>>> from protocol.automaton import Automaton, stay
>>> from protocol.system import System
>>> from protocol.topology import Topology
>>> class Idle(Automaton[int]):
...     def initial(self): return 0
...     def step(self, state, event): return stay(state)
>>> vocab = system_vocabulary(System(Topology.parse("0.B-1.F"), Idle()))
>>> deliver, tick = vocab.footprints[("deliver", 0)], vocab.footprints[("tick", 0)]
>>> sorted(deliver.writes), deliver.dependent(tick)
([('h', 0), ('m', 1), ('t', 1)], False)
"""

from __future__ import annotations

from dataclasses import dataclass, field

from protocol.checker.model import Action, ActionKind
from protocol.network import Startup
from protocol.wiring import Wired

__all__ = [
    "Footprint",
    "Token",
    "Transition",
    "Vocabulary",
    "everything",
    "send_tokens",
    "system_vocabulary",
    "transition_of",
]

Token = tuple[str, int]
"""A piece of a global state: ``("m", module)``, ``("h", channel)`` (its head), ``("t",
channel)`` (its tail), ``("mask", 0)`` (present links), ``("b", i)`` (a budget), ``("w", i)``
(a world slot)."""

Transition = tuple[str, int]
"""An action without its message index or reading: ``(kind, channel or module or -1)``."""


@dataclass(frozen=True)
class Footprint:
    """What a transition reads and writes (a superset, over every state where it is taken)."""

    reads: frozenset[Token] = frozenset()
    writes: frozenset[Token] = frozenset()

    def dependent(self, other: Footprint) -> bool:
        """One writes what the other reads or writes (else they commute and never disable
        each other)."""
        return bool(self.writes & (other.reads | other.writes) or other.writes & self.reads)


@dataclass
class Vocabulary:
    """Every transition of a model: its footprint, and its guard (tokens whose writers may
    enable it when disabled). A guard of ``None`` is computed in the state (`PartialOrder`:
    the global tick of discrete time, enabled once every overdue message is delivered)."""

    footprints: dict[Transition, Footprint] = field(default_factory=dict)
    guards: dict[Transition, frozenset[Token] | None] = field(default_factory=dict)

    def add(
        self,
        t: Transition,
        reads: frozenset[Token],
        writes: frozenset[Token],
        guard: frozenset[Token] | None,
    ) -> None:
        # What may *disable* a transition is in its footprint (a delivery is disabled only by
        # taking the channel's head, which it writes itself); the guard is what may enable it.
        self.footprints[t] = Footprint(reads, writes)
        self.guards[t] = guard


def transition_of(action: Action) -> Transition:
    """The transition an action belongs to (deliveries of one channel form one transition)."""
    return (action.kind, action.a)


def _set(*tokens: Token) -> frozenset[Token]:
    return frozenset(tokens)


def send_tokens(system: Wired, m: int) -> frozenset[Token]:
    """What module ``m`` may write when it sends: the tails of the channels out of the ports
    its automaton declares (`Automaton.sends_on`), heads too when capacity is bounded."""
    bounded = system.network.capacity is not None
    out: set[Token] = set()
    for c in system.wiring.channels_from(m, system.automaton.sends_on):
        out |= {("h", c), ("t", c)} if bounded else {("t", c)}
    return frozenset(out)


def system_vocabulary(system: Wired) -> Vocabulary:
    """The transitions of a plain `protocol.system.System` with their footprints.

    Static: a footprint covers every state in which the transition may be taken. Topology
    changes (attach, detach) and broadcast commands touch everything.
    """
    n, net, env = system.n, system.network, system.environment
    wiring, layout = system.wiring, system.layout
    bounded = net.capacity is not None
    every = frozenset(
        [("m", m) for m in range(n)]
        + [(x, c) for c in range(system.channels) for x in ("h", "t")]
        + [("mask", 0)]
        + [("b", i) for i in range(4)]
        + [("w", i) for i in range(layout.world_count)]
    )

    def pop(c: int) -> frozenset[Token]:
        return _set(("h", c), ("t", c)) if bounded else _set(("h", c))

    def sends(m: int) -> frozenset[Token]:
        return send_tokens(system, m)

    links = frozenset() if wiring.static else _set(("mask", 0))
    sensed = (
        frozenset() if layout.sensor is None else _set(("w", layout.sensor - layout.world_slot))
    )
    vocab = Vocabulary()
    for c in range(system.channels):
        m = wiring.dst[c].module
        vocab.add(
            (ActionKind.DELIVER, c), links, _set(("m", m)) | pop(c) | sends(m), _set(("t", c))
        )
        if net.lossy:
            vocab.add((ActionKind.DROP, c), frozenset(), pop(c), _set(("t", c)))
        if net.duplicating:
            vocab.add((ActionKind.DUP, c), frozenset(), _set(("h", c), ("t", c)), _set(("h", c)))
    if system.ticks and not net.timed:
        for m in range(n):
            vocab.add(
                (ActionKind.TICK, m), links | sensed, _set(("m", m)) | sends(m), _set(("m", m))
            )
    elif system.ticks:
        vocab.add((ActionKind.TICK, -1), every, every, None)
    # Only transitions that can occur: a disabled one in a stubborn set adds its enablers.
    for m in range(n) if system.startup is Startup.INTERLEAVED else ():
        vocab.add((ActionKind.START, m), links, _set(("m", m)) | sends(m), _set(("m", m)))
    if env.quiet:
        return vocab
    for i in wiring.attachable:
        vocab.add((ActionKind.ATTACH, i), every, every, _set(("mask", 0), ("b", 0)))
    for i in wiring.detachable:
        vocab.add((ActionKind.DETACH, i), every, every, _set(("mask", 0), ("b", 0)))
    for m in env.crash:
        mine = _set(("m", m), ("b", 1))
        vocab.add((ActionKind.CRASH, m), frozenset(), mine, mine)
    for m in range(n) if env.restarts else ():
        vocab.add(
            (ActionKind.RESTART, m), _set(("mask", 0)), _set(("m", m)) | sends(m), _set(("m", m))
        )
    for m in range(n) if env.readings else ():
        mine = _set(("m", m), ("b", 2))
        vocab.add((ActionKind.SENSE, m), links, mine | sends(m), mine)
    if env.commands and env.broadcast:
        vocab.add((ActionKind.COMMAND, -1), every, every, _set(("b", 3)))
    for m in range(n) if env.commands and not env.broadcast else ():
        mine = _set(("m", m), ("b", 3))
        vocab.add((ActionKind.COMMAND, m), links, mine | sends(m), mine)
    return vocab


def everything(vocab: Vocabulary) -> Vocabulary:
    """The same transitions, each reading and writing every token (no two independent)."""
    tokens: frozenset[Token] = frozenset()
    for f in vocab.footprints.values():
        tokens |= f.reads | f.writes
    out = Vocabulary()
    for t in vocab.footprints:
        out.add(t, tokens, tokens, tokens)
    return out
