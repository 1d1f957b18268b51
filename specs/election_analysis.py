"""Exact numbers for the Itai–Rodeh election: expected rounds and P(elected within L rounds).

A *round* is one draw of ids by the modules still in the running: rounds are counted from 1,
and the count goes up when the first module enters a higher round (the reward `round_reward`:
the rise of `specs.election.max_round` along an action, measured on the real successor
states, before the relative-round abstraction). Everything is computed on the explored model
by `protocol.checker.markov` and `protocol.checker.rewards`:

- on FIFO links every delivery commutes with every other (each module has one incoming
  channel), so every scheduler gives the same numbers and one scheduler suffices
  (`protocol.checker.reduce.Scheduled`, a Markov chain): exact fractions up to N = 6;
- on non-FIFO links the schedule matters (a new round's message can overtake an old one and
  knock a tied module out), so minimum and maximum over schedulers are both reported.

`rounds_closed_form` is an independent check by hand: with FIFO links the modules tied at
the highest id are exactly the next round's candidates, so with ``j`` candidates the number
``t`` tied at the maximum has ``P(t) = sum_m C(j, t) (1/K)^t ((m - 1)/K)^(j - t)`` and the
expected rounds solve ``E(j) = 1 + sum_{t >= 2} P(t) E(t)``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from fractions import Fraction
from functools import cache
from math import comb
from typing import Any

from protocol.automaton import Receive
from protocol.checker import Bounds, Symmetry, explore
from protocol.checker.bfs import Exploration
from protocol.checker.markov import Chain, chain_of, expected_reward, fair_avoidance, probability
from protocol.checker.model import Action
from protocol.checker.reduce import Scheduled
from protocol.checker.rewards import Paid, expected_reward_exact, reward_bounded, rewards_of
from protocol.election import ElectionState, Rounds, Status
from protocol.network import Order
from protocol.system import View
from specs.election import LIVE, elected, election_system, max_round

__all__ = [
    "ElectionAnalysis",
    "analyse_election",
    "election_chain",
    "round_reward",
    "rounds_closed_form",
    "within_closed_form",
]

Number = Fraction | float


def round_reward(view: View, action: Action) -> int:
    """How many rounds ``action`` starts: the rise of the highest live round it causes.

    Only a delivery to an active module can start a round (its own message came back with
    the clash bit): the receiver's step is run on the message to see its new round.
    """
    if action.kind != "deliver":
        return 0
    system = view.system
    receiver = system.channel_ends(action.a)[1]
    state = view.modules[receiver.module]
    if not isinstance(state, ElectionState) or state.status is not Status.ACTIVE:
        return 0
    msg = view.channel(action.a)[max(action.b, 0)]
    before = max_round(view)
    rises = {
        o.state.round - before if o.state.status in LIVE else 0
        for o in system.automaton.step(state, Receive(receiver.port, msg))
    }
    if len(rises) != 1:
        raise ValueError(f"{action} starts a round on some outcomes only")
    return max(0, rises.pop())


@dataclass
class ElectionAnalysis:
    """What `analyse_election` found (``(min, max)`` pairs over schedulers)."""

    modules: int
    ids: int
    rounds: Rounds
    order: Order
    states: int
    transitions: int
    symmetry_order: int
    scheduled: bool
    explore_seconds: float
    solve_seconds: float
    expected_rounds: tuple[Number, Number]
    within: list[tuple[Fraction, Fraction]] = field(default_factory=list)
    fair_probability_one: bool = True
    min_probability: Number = Fraction(1)

    def summary(self) -> dict[str, Any]:
        """A JSON-ready dictionary (fractions as strings and decimals)."""
        lo, hi = self.expected_rounds
        return {
            "modules": self.modules,
            "ids": self.ids,
            "rounds": self.rounds.value,
            "links": self.order.value,
            "states": self.states,
            "transitions": self.transitions,
            "symmetry_order": self.symmetry_order,
            "one_scheduler": self.scheduled,
            "seconds": round(self.explore_seconds + self.solve_seconds, 3),
            "expected_rounds": {"min": _json(lo), "max": _json(hi)},
            "elected_within": [
                {"rounds": n, "min": _json(a), "max": _json(b)}
                for n, (a, b) in enumerate(self.within, start=1)
            ],
            "probability_one_under_fairness": self.fair_probability_one,
            "min_probability_elected": _json(self.min_probability),
        }


def _json(x: Number) -> dict[str, Any]:
    if isinstance(x, Fraction):
        return {"fraction": str(x), "decimal": float(x)}
    return {"fraction": None, "decimal": x}


def analyse_election(
    n: int,
    ids: int | None = None,
    *,
    rounds: Rounds = Rounds.NUMBERS,
    order: Order = Order.FIFO,
    symmetry: bool = True,
    scheduled: bool | None = None,
    bound: int = 5,
    max_states: int | None = None,
) -> ElectionAnalysis:
    """Build, explore and solve the election on a ring of ``n`` with ids ``1..ids``.

    ``scheduled`` (default: on FIFO links) analyses one scheduler only; see the module doc.
    """
    k = ids if ids is not None else n
    chain, exp, one = election_chain(
        n,
        k,
        rounds=rounds,
        order=order,
        symmetry=symmetry,
        scheduled=scheduled,
        max_states=max_states,
    )
    sym = chain.symmetry
    start = time.perf_counter()
    target = chain.states_where(elected)
    paid = rewards_of(chain, round_reward)
    result = ElectionAnalysis(
        n,
        k,
        rounds,
        order,
        len(exp.graph),
        exp.transitions,
        sym.order if sym else 1,
        one,
        exp.seconds,
        0.0,
        _expected(chain, target, paid, one),
    )
    lows = reward_bounded(chain, target, paid, bound - 1, objective="min")
    highs = lows if one else reward_bounded(chain, target, paid, bound - 1, objective="max")
    result.within = list(zip(lows, highs, strict=True))
    result.fair_probability_one = fair_avoidance(chain, target) is None
    # On one scheduler's chain the exact expectation above exists only if the target is
    # reached with probability 1 (a closed set missing it makes the system singular).
    result.min_probability = Fraction(1) if one else probability(chain, target, objective="min")
    result.solve_seconds = time.perf_counter() - start
    return result


def election_chain(
    n: int,
    ids: int,
    *,
    rounds: Rounds = Rounds.NUMBERS,
    order: Order = Order.FIFO,
    symmetry: bool = True,
    scheduled: bool | None = None,
    max_states: int | None = None,
) -> tuple[Chain, Exploration, bool]:
    """The explored election as a Markov chain (one scheduler) or MDP, and whether it is one
    scheduler's (see `analyse_election`); `specs.export` writes it for other tools."""
    one = order is Order.FIFO if scheduled is None else scheduled
    system = election_system(n, ids=ids, rounds=rounds, order=order, count_rounds=True)
    model = Scheduled(system) if one else system
    sym = Symmetry(system) if symmetry else None
    exp = explore(model, symmetry=sym, edges=False, bounds=Bounds(max_states=max_states))
    return chain_of(exp), exp, one


def _expected(chain: Chain, target: frozenset[int], paid: Paid, one: bool) -> tuple[Number, Number]:
    if one:
        e = 1 + expected_reward_exact(chain, target, paid)
        return e, e
    lo = 1 + expected_reward(chain, target, round_reward, objective="min")
    hi = 1 + expected_reward(chain, target, round_reward, objective="max")
    return lo, hi


# -- by hand -----------------------------------------------------------------------------------
def _tied_at_max(j: int, k: int, t: int) -> Fraction:
    """P(exactly ``t`` of ``j`` uniform draws from 1..k equal the maximum)."""
    return sum(
        (comb(j, t) * Fraction(1, k) ** t * Fraction(m - 1, k) ** (j - t) for m in range(1, k + 1)),
        Fraction(0),
    )


@cache
def rounds_closed_form(j: int, k: int) -> Fraction:
    """Expected rounds with ``j`` candidates drawing from ``1..k`` (FIFO links, by hand)."""
    if j == 1:
        return Fraction(1)
    rest = sum((_tied_at_max(j, k, t) * rounds_closed_form(t, k) for t in range(2, j)), Fraction(0))
    return (1 + rest) / (1 - _tied_at_max(j, k, j))


@cache
def within_closed_form(j: int, k: int, rounds: int) -> Fraction:
    """P(elected within ``rounds`` rounds) with ``j`` candidates drawing from ``1..k``."""
    if rounds == 0:
        return Fraction(0)
    if j == 1:
        return Fraction(1)
    return _tied_at_max(j, k, 1) + sum(
        (_tied_at_max(j, k, t) * within_closed_form(t, k, rounds - 1) for t in range(2, j + 1)),
        Fraction(0),
    )
