"""Reward-bounded reachability and exact expected rewards, for rewards that count rounds.

`protocol.checker.markov.bounded_probability` bounds the number of *transitions*; a protocol
round is many transitions, and how many depends on the schedule. Here the bound is on an
integer *reward* paid by actions (one per round started, say):

- `reward_bounded` gives P(target is reached having paid at most ``b``), exactly, for every
  ``b`` up to a budget, minimised or maximised over schedulers;
- `expected_reward_exact` gives the expected reward until the target on a Markov chain
  (one action per state, or every scheduler equivalent), exactly, by eliminating the
  zero-reward part first: the linear system left has one unknown per state entered by a
  paying action ("round starts"), solved strongly connected component by component.

Both need the zero-reward transitions outside the target to be acyclic (within a round the
protocol makes progress); a `MarkovError` says so otherwise.

Examples
--------
Two coins flipped at start and at every tick until they agree, one unit per tick:

>>> from protocol.checker import explore
>>> from protocol.checker.markov import chain_of
>>> from specs.toys import agree, coins
>>> system, _ = coins(2)
>>> chain = chain_of(explore(system))
>>> target = chain.states_where(agree)
>>> [str(p) for p in reward_bounded(chain, target, lambda view, action: 1, 3)]
['1/2', '3/4', '7/8', '15/16']
>>> expected_reward_exact(chain, target, lambda view, action: 1)
Fraction(1, 1)
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from fractions import Fraction
from typing import Any, Literal

from protocol.checker.markov import Chain, MarkovError
from protocol.checker.model import Action
from protocol.checker.scc import strongly_connected
from protocol.guard import checkpoint

__all__ = ["Reward", "expected_reward_exact", "reward_bounded", "rewards_of"]

Reward = Callable[[Any, Action], int]
"""``reward(view, action)``: what taking ``action`` in a state with that view pays."""

Paid = list[list[int]]
"""Rewards already computed by `rewards_of` (pass them to save recomputing)."""

_ZERO, _ONE = Fraction(0), Fraction(1)


def rewards_of(chain: Chain, reward: Reward | Paid) -> Paid:
    """The reward of every choice of every state (non-negative integers)."""
    if isinstance(reward, list):
        return reward
    out: Paid = []
    for i, row in enumerate(chain.choices):
        if not row:
            out.append([])
            continue
        view = chain.model.view(chain.keys[i])
        paid = [int(reward(view, choice.action)) for choice in row]
        if any(r < 0 for r in paid):
            raise MarkovError(f"negative reward in state {i}: rewards must be >= 0")
        out.append(paid)
    return out


def _zero_order(chain: Chain, goal: frozenset[int], paid: list[list[int]]) -> list[int]:
    """States in an order where every zero-reward successor comes first (sinks first)."""
    order: list[int] = []
    mark = bytearray(chain.states)  # 0 new, 1 on the stack, 2 done
    for root in range(chain.states):
        if mark[root]:
            continue
        stack = [(root, _zero_successors(chain, goal, paid, root))]
        mark[root] = 1
        while stack:
            v, it = stack[-1]
            for w in it:
                if mark[w] == 1:
                    raise MarkovError(
                        "a cycle of zero-reward transitions outside the target: "
                        "the reward does not count progress"
                    )
                if not mark[w]:
                    mark[w] = 1
                    stack.append((w, _zero_successors(chain, goal, paid, w)))
                    break
            else:
                stack.pop()
                mark[v] = 2
                order.append(v)
    return order


def _zero_successors(
    chain: Chain, goal: frozenset[int], paid: list[list[int]], v: int
) -> Iterable[int]:
    if v in goal:
        return iter(())
    return iter(
        [j for c, ch in enumerate(chain.choices[v]) if paid[v][c] == 0 for _, j in ch.outcomes]
    )


def reward_bounded(
    chain: Chain,
    target: Iterable[int],
    reward: Reward | Paid,
    budget: int,
    *,
    objective: Literal["min", "max"] = "min",
) -> list[Fraction]:
    """P(reach ``target`` having paid at most ``b``) for ``b = 0..budget``, exactly."""
    goal = frozenset(target)
    paid = rewards_of(chain, reward)
    order = _zero_order(chain, goal, paid)
    better = min if objective == "min" else max
    layers: list[list[Fraction]] = []
    for b in range(budget + 1):
        value = [_ZERO] * chain.states
        for done, i in enumerate(order):
            if not done % 1024:
                checkpoint(b * len(order) + done, (budget + 1) * len(order), unit="states")
            if i in goal:
                value[i] = _ONE
                continue
            row = chain.choices[i]
            if not row:
                continue
            scores = []
            for c, choice in enumerate(row):
                r = paid[i][c]
                if r > b:
                    scores.append(_ZERO)
                    continue
                source = value if r == 0 else layers[b - r]
                outcomes = choice.outcomes
                if len(outcomes) == 1:  # certain: no arithmetic
                    scores.append(source[outcomes[0][1]])
                else:
                    scores.append(sum((p * source[j] for p, j in outcomes), _ZERO))
            value[i] = scores[0] if len(scores) == 1 else better(scores)
        layers.append(value)
    return [sum((p * layer[i] for p, i in chain.initial), _ZERO) for layer in layers]


def expected_reward_exact(chain: Chain, target: Iterable[int], reward: Reward | Paid) -> Fraction:
    """Expected reward paid until ``target`` on a Markov chain, exactly (see module doc).

    Every state must have at most one choice, and the target must be reached with
    probability 1 (else the expectation is infinite: `MarkovError`).
    """
    if not chain.is_dtmc:
        raise MarkovError("expected_reward_exact needs one choice per state (a Markov chain)")
    return _Elimination(chain, frozenset(target), rewards_of(chain, reward)).solve()


Form = tuple[Fraction, dict[int, Fraction]]
"""An expectation as an affine form: constant + sum of coefficient * x[round start]."""


class _Elimination:
    """Affine forms over the round starts (zero-reward part eliminated), then the solve."""

    def __init__(self, chain: Chain, goal: frozenset[int], paid: Paid) -> None:
        self.chain, self.goal, self.paid = chain, goal, paid
        self.forms: list[Form | None] = [None] * chain.states

    def solve(self) -> Fraction:
        for i in _zero_order(self.chain, self.goal, self.paid):
            self.forms[i] = self._form(i)
        starts = sorted(
            {
                j
                for i, row in enumerate(self.chain.choices)
                if row and self.paid[i][0]
                for _, j in row[0].outcomes
                if j not in self.goal
            }
        )
        graph = {s: list(self.form(s)[1]) for s in starts}
        solved: dict[int, Fraction] = {}
        for comp in strongly_connected(starts, graph.__getitem__):  # sinks first
            solved.update(_solve_component(comp, self.forms, solved))
        total = _ZERO
        for p, i in self.chain.initial:
            constant, coeffs = self.form(i)
            total += p * (constant + sum((v * solved[k] for k, v in coeffs.items()), _ZERO))
        return total

    def form(self, i: int) -> Form:
        found = self.forms[i]
        assert found is not None, "zero-reward successors come first"
        return found

    def _form(self, i: int) -> Form:
        if i in self.goal:
            return _ZERO, {}
        row = self.chain.choices[i]
        if not row:
            raise MarkovError(f"state {i} has no successor and is not a target: infinite")
        outcomes, paid = row[0].outcomes, self.paid[i][0]
        if len(outcomes) == 1 and not paid:  # certain and free: the successor's own form
            return self.form(outcomes[0][1])
        constant, coeffs = Fraction(paid), dict[int, Fraction]()
        for p, j in outcomes:
            if paid:  # a paying step: j is a round start (or the target, worth 0)
                if j not in self.goal:
                    coeffs[j] = coeffs.get(j, _ZERO) + p
                continue
            sub_constant, sub_coeffs = self.form(j)
            constant += p * sub_constant
            for k, v in sub_coeffs.items():
                coeffs[k] = coeffs.get(k, _ZERO) + p * v
        return constant, coeffs


def _solve_component(
    comp: list[int], forms: list[Form | None], known: dict[int, Fraction]
) -> dict[int, Fraction]:
    """Gauss–Jordan on one component: x_s - sum_{t in comp} c_st x_t = const_s + known part."""
    inside = set(comp)
    rows: dict[int, dict[int, Fraction]] = {}
    for s in comp:
        form = forms[s]
        assert form is not None
        constant, coeffs = form
        row: dict[int, Fraction] = {s: _ONE}
        rhs = constant
        for t, c in coeffs.items():
            if t in inside:
                row[t] = row.get(t, _ZERO) - c
            else:
                rhs += c * known[t]
        row[-1] = rhs
        rows[s] = row
    for s in comp:
        pivot = rows[s].pop(s)
        if pivot == 0:
            raise MarkovError("the target is missed with positive probability: infinite")
        row = {k: v / pivot for k, v in rows[s].items()}
        for t in comp:
            other = rows[t]
            if t == s or s not in other:
                continue
            factor = other.pop(s)
            for k, v in row.items():
                other[k] = other.get(k, _ZERO) - factor * v
        row[s] = _ONE
        rows[s] = row
    return {s: rows[s][-1] for s in comp}
