"""Toy protocols whose answers are known by hand, and their known-buggy variants.

They prove the checker before it judges the paper: a token ring (state counts, fairness), a
two-module mutual exclusion with a known race (shortest counterexample), and synchronous coin
flipping (expected rounds). Each returns a `System` plus its named properties.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from protocol.automaton import Automaton, Event, Outcomes, Receive, Send, Start, Tick, stay, uniform
from protocol.checker.properties import (
    Property,
    Reads,
    always,
    deadlock,
    eventually,
    sometimes,
    stabilises,
    whole,
)
from protocol.network import Network, Overflow
from protocol.system import System, View
from protocol.topology import End, Link, Port, Topology
from specs.config import ModelConfig
from specs.registry import Built, ModelSpec, register

__all__ = [
    "Coins",
    "Mutex",
    "TokenPasser",
    "coins",
    "mutex",
    "ring",
    "token_ring",
]


def ring(n: int) -> Topology:
    """The rolling-track ring ``i.B-(i+1).F`` (a 2-ring uses two links between the modules)."""
    return Topology(
        n, (Link(End(i, Port.BACK), End((i + 1) % n, Port.FRONT)) for i in range(n)), multi=n == 2
    )


# -- token ring --------------------------------------------------------------------------------
class TokenPasser(Automaton[bool]):
    """Holds a token or not; a tick passes a held token out of BACK.

    The buggy variant ``keep=True`` forgets to drop the token it passes on, duplicating it.
    """

    name = "token"
    sends_on = frozenset({Port.BACK})

    def __init__(self, *, keep: bool = False) -> None:
        self.keep = keep

    def initial(self) -> bool:
        return False

    def step(self, state: bool, event: Event) -> Outcomes[bool]:
        if isinstance(event, Receive) and event.msg == "token":
            return stay(True)
        if isinstance(event, Tick) and state:
            return stay(self.keep, Send(Port.BACK, "token"))
        return stay(state)


def _holds(state: object) -> bool:
    return state is True


def _every(msg: object) -> bool:
    return True


def _tokens(view: View) -> int:
    return sum(1 for s in view.modules if s is True) + len(view.in_flight())


def token_ring(n: int, *, keep: bool = False) -> tuple[System, list[Property]]:
    """A token starting at module 0 circulates; 2n states, each with one transition."""
    # A capacity bound keeps the buggy (duplicating) variant finite: a full channel loses the
    # extra token, which the one-token property catches long before.
    net = Network(capacity=2, overflow=Overflow.DROP)
    system = System(
        ring(n), TokenPasser(keep=keep), network=net, initial=[(True,) + (False,) * (n - 1)]
    )
    last = n - 1
    props = [
        always(
            "one token",
            lambda v: _tokens(v) == 1,
            "exactly one token, held or in flight",
            reads=Reads(modules=_holds, messages=_every),
        ),
        eventually("token reaches the last module", lambda v: v.modules[last] is True),
        sometimes("token in flight", lambda v: bool(v.in_flight()), reads=Reads(messages=_every)),
    ]
    return system, props


# -- mutual exclusion ---------------------------------------------------------------------------
@dataclass(frozen=True)
class MutexState:
    phase: str = "idle"  # idle, want, crit
    deferred: Port | None = None


class Mutex(Automaton[MutexState]):
    """Request/grant mutual exclusion between two linked modules.

    ``rule``: ``"naive"`` grants every request at once (the known race: both enter);
    ``"port"`` breaks ties by port, a wanting module yields to a request on its FRONT port
    and defers one on BACK (correct on ``0.B-1.F``); ``"defer"`` defers every request (nobody
    ever enters: mutual exclusion holds only vacuously).
    """

    name = "mutex"

    def __init__(self, rule: str = "port") -> None:
        if rule not in ("naive", "port", "defer"):
            raise ValueError(f"unknown mutex rule {rule!r} (naive, port, defer)")
        self.rule = rule

    def initial(self) -> MutexState:
        return MutexState()

    def step(self, state: MutexState, event: Event) -> Outcomes[MutexState]:
        if isinstance(event, Tick):
            if state.phase == "idle":
                return stay(MutexState("want"), Send(Port.FRONT, "req"), Send(Port.BACK, "req"))
            if state.phase == "crit":
                grant = (Send(state.deferred, "ok"),) if state.deferred is not None else ()
                return stay(MutexState("idle"), *grant)
            return stay(state)
        if not isinstance(event, Receive):
            return stay(state)
        if event.msg == "ok":
            return stay(MutexState("crit", state.deferred) if state.phase == "want" else state)
        if event.msg == "req":
            yields = self.rule == "naive" or (state.phase == "idle" and self.rule != "defer")
            yields = yields or (
                self.rule == "port" and state.phase == "want" and event.port is Port.FRONT
            )
            if yields:
                return stay(state, Send(event.port, "ok"))
            return stay(MutexState(state.phase, event.port))
        return stay(state)


def _in_crit(state: object) -> bool:
    return isinstance(state, MutexState) and state.phase == "crit"


def _crit(view: View) -> int:
    return sum(1 for s in view.modules if isinstance(s, MutexState) and s.phase == "crit")


def mutex(rule: str = "port") -> tuple[System, list[Property]]:
    """Two modules on ``0.B-1.F`` competing for a critical section."""
    system = System(Topology.parse("0.B-1.F"), Mutex(rule))
    props = [
        always("mutual exclusion", lambda v: _crit(v) <= 1, reads=Reads(modules=_in_crit)),
        sometimes("someone enters", lambda v: _crit(v) == 1, reads=Reads(modules=_in_crit)),
        eventually("someone eventually enters", lambda v: _crit(v) >= 1),
        deadlock("no deadlock"),
    ]
    return system, props


# -- coin flipping -------------------------------------------------------------------------------
class Coins(Automaton[int]):
    """Flips a fair coin at start and at every tick (the synchronous coin game)."""

    name = "coin"

    def initial(self) -> int:
        return 0

    def step(self, state: int, event: Event) -> Outcomes[int]:
        if isinstance(event, Start | Tick):
            return uniform([(0, ()), (1, ())])
        return stay(state)


def _agree(view: View) -> bool:
    return len(set(view.modules)) == 1


def coins(n: int) -> tuple[System, list[Property]]:
    """n modules flip together every tick until all agree: 2^(n-1) expected rounds."""
    topology = Topology(n, (Link(End(i, Port.BACK), End(i + 1, Port.FRONT)) for i in range(n - 1)))
    system = System(topology, Coins(), network=Network(deadline=0))
    props = [
        sometimes("all agree", _agree, reads=Reads(modules=whole)),
        eventually(
            "eventually all agree", _agree, "fails: outcomes are chosen by an adversary here"
        ),
        stabilises("agreement stabilises", _agree, "fails: agreement never lasts for sure"),
    ]
    return system, props


def agree(view: Any) -> bool:
    """All modules show the same face (the coin game's target)."""
    return _agree(view)


# -- registration ----------------------------------------------------------------------------------
def _build_token_ring(args: ModelConfig) -> Built:
    system, props = token_ring(args.n, keep=args.variant == "duplicating")
    return Built(system, props, f"a token passed round a ring of {args.n}")


def _build_mutex(args: ModelConfig) -> Built:
    rule = {"naive": "naive", "deferring": "defer"}.get(args.variant or "", "port")
    system, props = mutex(rule)
    return Built(system, props, f"two-module mutual exclusion, rule {rule!r}")


def _build_coins(args: ModelConfig) -> Built:
    system, props = coins(args.n)
    return Built(system, props, f"{args.n} coins flipped together until they agree")


register(
    ModelSpec(
        "token-ring",
        "toy: one token circulating a ring (2n states)",
        _build_token_ring,
        variants=("duplicating",),
        default_modules=4,
        min_modules=2,
        max_modules=100,
        too_big="2n states, but a step costs n^2: 100 modules take ~10 s, 150 a minute",
    )
)
register(
    ModelSpec(
        "mutex",
        "toy: request/grant mutual exclusion of two modules",
        _build_mutex,
        variants=("naive", "deferring"),
        default_modules=2,
        min_modules=2,
        max_modules=2,
        too_big="the mutex is two modules on 0.B-1.F",
    )
)
register(
    ModelSpec(
        "coins",
        "toy: synchronous coin flipping, 2^(n-1) expected rounds",
        _build_coins,
        max_modules=12,
        too_big="2^n states, each with 2^n outcomes: 12 modules take minutes",
    )
)
