"""Itai–Rodeh leader election on the module ring: models, properties, and ``rolltrack check``.

The model is every module of `specs.toys.ring` running `protocol.election.Election`, over
FIFO links (the default) or unordered ones. Two state maps make it finite and small without
changing any answer (`election_abstraction`, applied through
`protocol.checker.reduce.Abstracted`):

- *round numbers relative to the lowest live round*: the protocol only compares rounds, so
  every round number is shifted so that the lowest one held by an active module (or the
  leader) is 0; a message from an older round is only ever purged or relayed, so it is
  clamped to -1. Live rounds then differ by at most one (`properties` checks it);
- *hop counts above the circuit clamped*: an active module only tests ``hop_count == N``, so
  all counts above ``N + 1`` behave alike. On non-FIFO links a message can circle the ring
  again and again while a higher one is delayed, so without the clamp the model is infinite
  (see ``tests/specs/test_election.py``).

Properties: never more than one leader; someone is always still a candidate (or the leader);
when nothing can happen any more, exactly one module is the leader (it knows it: ``LEADER``)
and every other is passive (it knows it is not). "A leader is eventually elected" is also
listed as a plain ``eventually``: it fails, correctly, because the checker treats the random
draws as adversarial (perpetual clashes are a lasso); the probability-1 claim is the Markov
analysis of `specs.election_analysis`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from protocol.checker.properties import Property, Reads, always, deadlock, eventually, sometimes
from protocol.checker.reduce import Abstracted
from protocol.config import option
from protocol.election import Election, ElectionMsg, ElectionState, Rounds, Status
from protocol.network import Network, Order, Startup
from protocol.system import System, View
from specs.config import ModelConfig, network_of
from specs.registry import Built, ModelSpec, SpecError, register
from specs.toys import ring

__all__ = [
    "elected",
    "election",
    "election_abstraction",
    "election_properties",
    "election_system",
    "leaders",
    "max_round",
]

LIVE = (Status.ACTIVE, Status.LEADER)


def leaders(view: View) -> int:
    """How many modules are the leader."""
    return sum(1 for s in view.modules if isinstance(s, ElectionState) and s.is_leader)


def elected(view: View) -> bool:
    """Exactly one module is the leader (the target of every probability)."""
    return leaders(view) == 1


def settled(view: View) -> bool:
    """One leader, every other module passive: each knows what it is."""
    statuses = [s.status for s in view.modules if isinstance(s, ElectionState)]
    return (
        statuses.count(Status.LEADER) == 1
        and statuses.count(Status.PASSIVE) == len(view.modules) - 1
    )


def max_round(view: View) -> int:
    """The highest round an active module or the leader is in (rounds counted from 0)."""
    rounds = [s.round for s in view.modules if isinstance(s, ElectionState) and s.status in LIVE]
    return max(rounds, default=0)


def _candidate(view: View) -> bool:
    # A module not started yet will start active: it counts.
    return any(
        not isinstance(s, ElectionState) or s.status is not Status.PASSIVE for s in view.modules
    )


def _clash_seen(view: View) -> bool:
    return any(isinstance(m, ElectionMsg) and m.clash for _, _, m in view.in_flight())


def _live_rounds_adjacent(view: View) -> bool:
    rounds = [s.round for s in view.modules if isinstance(s, ElectionState) and s.status in LIVE]
    return not rounds or max(rounds) - min(rounds) <= 1


def _is_leader(state: Any) -> bool:
    return isinstance(state, ElectionState) and state.is_leader


def _not_passive(state: Any) -> bool:
    return not isinstance(state, ElectionState) or state.status is not Status.PASSIVE


def _live_round(state: Any) -> Any:
    """What the round property reads of a module: the round of a live module."""
    return state.round if isinstance(state, ElectionState) and state.status in LIVE else None


def _clash_bit(msg: Any) -> Any:
    return True if isinstance(msg, ElectionMsg) and msg.clash else None


LEADER_READS = Reads(modules=_is_leader)
"""What the leader properties read of a state (for `protocol.checker.por`)."""


def election_properties() -> list[Property]:
    """The named properties of the election (the same list for every ring size)."""
    return [
        always(
            "at most one leader",
            lambda v: leaders(v) <= 1,
            "never two modules LEADER",
            reads=LEADER_READS,
        ),
        always(
            "a candidate remains",
            _candidate,
            "some module is still active or the leader (else nobody can ever be elected)",
            reads=Reads(modules=_not_passive),
        ),
        always(
            "live rounds differ by at most one",
            _live_rounds_adjacent,
            "what makes the relative-round abstraction finite",
            reads=Reads(modules=_live_round),
        ),
        deadlock(
            "ends with one leader who knows it",
            settled,
            "a state without successors has one LEADER and every other module passive",
        ),
        sometimes(
            "a clash is detected",
            _clash_seen,
            "non-vacuity: equal ids do happen",
            reads=Reads(messages=_clash_bit),
        ),
        sometimes(
            "a leader is elected",
            elected,
            "non-vacuity: some run elects a leader",
            reads=LEADER_READS,
        ),
        eventually(
            "a leader is eventually elected (adversarial draws)",
            elected,
            "fails: with the draws chosen by an adversary the ids can clash for ever",
        ),
    ]


# -- the abstraction ----------------------------------------------------------------------------
def election_abstraction(
    hop_cap: int, *, rounds_sent: bool = True, relative_rounds: bool = True
) -> Callable[[System, list[int]], list[int]]:
    """Shift rounds so the lowest live one is 0, clamp stale rounds to -1 and hops to ``hop_cap``.

    Exact for `Election` and its variants as long as no variant compares a hop count with
    anything at or above ``hop_cap`` (the circuit is ``N``, or ``N +- 1`` for a buggy one:
    pass ``N + 2``). Messages carry no rounds unless ``rounds_sent``; then only the modules'
    round counters move. ``relative_rounds=False`` keeps absolute rounds (only the hop clamp),
    for models whose rounds are capped instead (``Election(max_rounds=...)``).
    """
    memo: dict[tuple[str, int, int], int] = {}

    def shift_state(system: System, sid: int, base: int) -> int:
        found = memo.get(("s", sid, base))
        if found is None:
            shift = base if rounds_sent else 0
            state = system.states.values[sid]
            if isinstance(state, ElectionState) and (state.status in LIVE or state.pending):
                state = state._replace(
                    round=state.round - base if state.status in LIVE else state.round,
                    pending=tuple(_clamp(m, shift, hop_cap) for m in state.pending),
                )
            found = memo[("s", sid, base)] = system.states.id(state)
        return found

    def shift_channel(system: System, cid: int, base: int) -> int:
        found = memo.get(("c", cid, base))
        if found is None:
            timed, messages = system.network.timed, system.messages
            entries = []
            for entry in system.contents.values[cid]:
                mid = entry[0] if timed else entry
                new = messages.id(_clamp(messages.values[mid], base if rounds_sent else 0, hop_cap))
                entries.append((new, entry[1]) if timed else new)
            if system.network.order is Order.UNORDERED:
                entries.sort()
            found = memo[("c", cid, base)] = system.contents.id(tuple(entries))
        return found

    def abstract(system: System, vec: list[int]) -> list[int]:
        n = system.n
        rounds = [
            s.round
            for s in (system.states.values[i] for i in vec[:n])
            if isinstance(s, ElectionState) and s.status in LIVE
        ]
        base = min(rounds, default=0) if relative_rounds else 0
        out = [shift_state(system, sid, base) for sid in vec[:n]]
        out += [
            shift_channel(system, cid, base) if cid else 0 for cid in vec[n : system_end(system)]
        ]
        return out + vec[system_end(system) :]

    return abstract


def system_end(system: System) -> int:
    """The first slot after the channels (link mask and budgets follow)."""
    return system.n + system.channels


def _clamp(msg: Any, base: int, hop_cap: int) -> Any:
    if not isinstance(msg, ElectionMsg):
        return msg
    rnd = msg.round - base if msg.round - base >= -1 else -1
    return msg._replace(round=rnd, hop_count=min(msg.hop_count, hop_cap))


# -- building the model ------------------------------------------------------------------------
def election_system(
    n: int,
    *,
    ids: int | None = None,
    rounds: Rounds = Rounds.NUMBERS,
    order: Order = Order.FIFO,
    automaton: Election | None = None,
    count_rounds: bool = False,
    startup: Startup = Startup.TOGETHER,
) -> Abstracted:
    """``n`` modules on the rolling ring electing a leader; the abstracted, finite model.

    ``automaton`` replaces the protocol (a known-buggy variant, see
    `specs.election_variants`); ``count_rounds`` keeps round counters in the FIFO variant
    without round numbers (for counting rounds; the protocol ignores them). With
    ``Startup.TOGETHER`` the initial distribution has ``ids ** n`` branches; large rings
    start ``INTERLEAVED`` (each module draws when the scheduler starts it).
    """
    if n < 2:
        raise SpecError(f"an election ring needs at least 2 modules, got {n}")
    if ids is not None and ids < 1:
        raise SpecError(f"`ids` must be at least 1, got {ids}")
    program = automaton or Election(size=n, ids=ids, rounds=rounds, count_rounds=count_rounds)
    return Abstracted(
        ring(n),
        program,
        network=Network(order=order),
        ticks=False,
        startup=startup,
        wide=order is Order.UNORDERED or n > 6 or (ids or n) > 16,
        abstraction=election_abstraction(n + 2, rounds_sent=program.rounds is Rounds.NUMBERS),
    )


def election(n: int, **options: Any) -> tuple[Abstracted, list[Property]]:
    """The model and its properties (options as for `election_system`)."""
    return election_system(n, **options), election_properties()


# -- registration -------------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class ElectionConfig(ModelConfig):
    """``rolltrack check election``: Itai-Rodeh election on a ring of ``modules`` (size known)."""

    ids: int | None = option(None, "ids drawn from 1..K (default N)", metavar="K")
    rounds: str = option(
        Rounds.NUMBERS.value,
        "send round numbers (Itai-Rodeh) or not (valid on FIFO links only)",
        choices=tuple(r.value for r in Rounds),
    )


def _build(args: ElectionConfig) -> Built:
    from specs.election_variants import VARIANTS

    net = network_of(args, Network())
    if net.lossy or net.duplicating or net.timed or net.capacity is not None:
        raise SpecError("the election model takes `network` fifo or unordered only")
    if args.topology:
        raise SpecError("the election runs on a ring of `modules` N; it takes no `topology`")
    rounds = Rounds(args.rounds)
    automaton = None
    if args.variant is not None:
        if rounds is not Rounds.NUMBERS or args.network not in (None, "fifo"):
            raise SpecError(f"`variant` {args.variant} fixes its own `rounds` and `network`")
        automaton, rounds, forced = VARIANTS[args.variant](args.n, args.ids)
        net = Network(order=forced) if forced is not None else net
    system = election_system(
        args.n, ids=args.ids, rounds=rounds, order=net.order, automaton=automaton
    )
    what = args.variant or f"rounds {rounds.value}"
    # The adversarial `eventually` fails on every correct election (draws can clash for
    # ever): the command leaves it out so that its exit code tells correct from buggy; the
    # probability-1 claim is `rolltrack analyze election`'s.
    props = [p for p in election_properties() if p.kind.value != "eventually"]
    return Built(
        system,
        props,
        f"Itai-Rodeh election on a ring of {args.n}, ids 1..{args.ids or args.n}, "
        f"{net.order.value} links, {what}",
    )


def _variants() -> tuple[str, ...]:
    from specs.election_variants import VARIANTS

    return tuple(VARIANTS)


register(
    ModelSpec(
        "election",
        "Itai-Rodeh leader election on the module ring (size known)",
        _build,
        ElectionConfig,
        draws=lambda c: (c.n, c.ids or c.n),
        variants=_variants(),
        default_modules=3,
        min_modules=2,
        max_modules=6,
        too_big="states grow ~20x a module: 6 modules are ~10 million, 7 do not fit in memory",
    )
)
