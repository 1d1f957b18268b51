"""Probabilities and expected costs over an explored model: DTMC, and MDP min/max.

The explored graph with its outcome weights is a Markov decision process: in each state the
scheduler picks an action, and the action's outcomes are drawn with their probabilities. When
every state has at most one action it is a Markov chain. This module computes, from the
initial distribution,

- `probability`: of eventually reaching a target set (min and max over schedulers);
- `bounded_probability`: of reaching it within ``k`` steps;
- `expected_reward`: of the reward accumulated until the target is reached (for example the
  number of rounds), infinite when the target may be missed;
- `fair_avoidance`: whether some weakly fair scheduler avoids the target with positive
  probability (the "with probability 1, under fairness" question of a Las Vegas protocol).

Exact rational arithmetic for small models (elimination on sparse rows; an MDP by policy
iteration seeded with floating-point value iteration), floating point with sparse linear
algebra (scipy) for large ones. A state without actions stays where it is for ever.

Examples
--------
Two fair coins flipped at start and then at every tick until they agree: each flip agrees
with probability 1/2, so one tick is expected after the start.

>>> from protocol.checker import explore
>>> from specs.toys import agree, coins
>>> system, _ = coins(2)
>>> chain = chain_of(explore(system))
>>> target = chain.states_where(agree)
>>> probability(chain, target), expected_reward(chain, target, lambda view, action: 1)
(Fraction(1, 1), Fraction(1, 1))
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Iterable
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, Literal

from protocol.checker.bfs import Exploration
from protocol.checker.model import OVERFLOW, Action, Model
from protocol.checker.scc import strongly_connected
from protocol.checker.symmetry import Symmetry
from protocol.guard import checkpoint

__all__ = [
    "Chain",
    "IncompleteError",
    "MarkovError",
    "bounded_probability",
    "chain_of",
    "expected_reward",
    "fair_avoidance",
    "probability",
]

Objective = Literal["min", "max"]
Number = Fraction | float
FLOAT_TOLERANCE = 1e-9
"""How close to 1 a floating-point probability must be to count as certain."""
EXACT_LIMIT = 4000
"""Above this many states, `probability` and `expected_reward` default to floating point."""


class MarkovError(ValueError):
    """A question the explored model cannot answer (incomplete exploration, no scheduler...)."""


class IncompleteError(MarkovError):
    """The exploration stopped at a bound before the whole model was explored.

    ``parameter`` names the bound that stopped it (``max_states``, ``max_memory``...).
    """

    def __init__(self, stopped: str | None) -> None:
        super().__init__(
            f"the exploration stopped early at {stopped}, before the whole model was explored: "
            "probabilities need it all"
        )
        self.parameter = stopped


@dataclass(frozen=True)
class Choice:
    """One action of one state: its outcomes, fairness class and whether it is environment."""

    action: Action
    outcomes: tuple[tuple[Fraction, int], ...]
    fairness: Hashable | None


@dataclass
class Chain:
    """The explored graph as an MDP (a DTMC when no state has two choices)."""

    model: Model
    keys: list[Any]
    choices: list[list[Choice]]
    initial: list[tuple[Fraction, int]]
    symmetry: Symmetry | None = None
    """Set when the states are orbit representatives (a symmetry quotient)."""

    @property
    def states(self) -> int:
        return len(self.keys)

    @property
    def is_dtmc(self) -> bool:
        return all(len(c) <= 1 for c in self.choices)

    def states_where(self, predicate: Callable[[Any], bool]) -> frozenset[int]:
        return frozenset(i for i, k in enumerate(self.keys) if predicate(self.model.view(k)))


def chain_of(exp: Exploration) -> Chain:
    """The MDP of a complete exploration.

    A symmetry-reduced exploration gives the quotient, which preserves the probabilities and
    expected rewards of symmetric targets; `fair_avoidance` lifts it back to real states,
    since weak fairness cannot be judged on the quotient.
    """
    if not exp.complete:
        raise IncompleteError(exp.stopped)
    graph, model, sym = exp.graph, exp.model, exp.symmetry
    choices: list[list[Choice]] = []
    for key in graph.keys:
        row = []
        for action, branches in model.successors(key) if key != OVERFLOW else ():
            merged: dict[int, Fraction] = {}
            for p, k in branches:
                j = graph.index[sym.canonical(k) if sym else k]
                merged[j] = merged.get(j, Fraction(0)) + p
            row.append(
                Choice(
                    action, tuple((p, j) for j, p in merged.items()), model.fairness(key, action)
                )
            )
        choices.append(row)
    return Chain(model, list(graph.keys), choices, list(graph.initial), sym)


# -- graph precomputations ------------------------------------------------------------------
def _can_reach(chain: Chain, target: frozenset[int], *, every_choice: bool) -> set[int]:
    """States from which the target is reachable: for some scheduler (``every_choice=False``)
    or, with ``every_choice``, the complement of the states where some scheduler avoids it."""
    preds: dict[int, list[tuple[int, int]]] = {}
    for i, row in enumerate(chain.choices):
        for c, choice in enumerate(row):
            for _, j in choice.outcomes:
                preds.setdefault(j, []).append((i, c))
    if not every_choice:
        seen, todo = set(target), list(target)
        while todo:
            j = todo.pop()
            for i, _ in preds.get(j, ()):
                if i not in seen:
                    seen.add(i)
                    todo.append(i)
        return seen
    # Pmin > 0 exactly where every choice (and staying, when there is none) can reach the
    # target: the greatest fixed point of "all choices have an outcome in the set".
    good = set(target)
    changed = True
    while changed:
        changed = False
        for i, row in enumerate(chain.choices):
            if i not in good and row and all(any(j in good for _, j in ch.outcomes) for ch in row):
                good.add(i)
                changed = True
    return good


# -- exact linear algebra -------------------------------------------------------------------
def _solve_exact(
    rows: dict[int, dict[int, Fraction]], rhs: dict[int, Fraction]
) -> dict[int, Fraction]:
    """Solve ``x_i - sum_j rows[i][j] x_j = rhs_i`` exactly by sparse Gauss-Jordan elimination."""
    eq: dict[int, dict[int, Fraction]] = {}
    for i, given in rows.items():
        row = {j: -p for j, p in given.items() if j != i}
        row[i] = 1 - given.get(i, Fraction(0))
        row[-1] = rhs.get(i, Fraction(0))
        eq[i] = row
    order = sorted(eq)
    for done, i in enumerate(order):
        if not done % 64:  # the budgets of a guard in force (a solve can take minutes)
            checkpoint(done, len(order), unit="states solved")
        row = eq[i]
        pivot = row.pop(i)
        if pivot == 0:
            raise MarkovError("singular system (a state never leaves a set that misses the target)")
        for j in row:
            row[j] /= pivot
        for k, other in eq.items():
            if k == i or i not in other:
                continue
            factor = other.pop(i)
            for j, v in row.items():
                other[j] = other.get(j, Fraction(0)) - factor * v
        row[i] = Fraction(1)
    return {i: eq[i].get(-1, Fraction(0)) for i in order}


def _solve_float(
    rows: dict[int, dict[int, Fraction]], rhs: dict[int, Fraction]
) -> dict[int, float]:
    import numpy as np
    from scipy.sparse import csr_matrix, identity
    from scipy.sparse.linalg import spsolve

    order = sorted(rows)
    pos = {i: n for n, i in enumerate(order)}
    data, ri, ci = [], [], []
    for i in order:
        for j, p in rows[i].items():
            data.append(float(p))
            ri.append(pos[i])
            ci.append(pos[j])
    size = len(order)
    matrix = identity(size, format="csr") - csr_matrix((data, (ri, ci)), shape=(size, size))
    b = np.array([float(rhs.get(i, 0)) for i in order])
    x = np.atleast_1d(spsolve(matrix.tocsc(), b))
    return {i: float(x[pos[i]]) for i in order}


@dataclass
class _Problem:
    """Values to find on ``unknown`` states, given the ``fixed`` ones (targets, hopeless)."""

    chain: Chain
    unknown: set[int]
    fixed: dict[int, Number]
    exact: bool
    reward: Callable[[int, int], Fraction] | None = None

    def evaluate(self, policy: dict[int, int]) -> dict[int, Number]:
        """Values of the Markov chain that ``policy`` induces; states that cannot reach a
        fixed state under it are worth 0 (they stay out of the target for ever)."""
        chain, unknown = self.chain, self.unknown
        live = _policy_reach(chain, policy, unknown)
        if self.reward is not None and live != unknown:
            raise MarkovError("a scheduler misses the target: the expected reward is infinite")
        zero: Number = Fraction(0) if self.exact else 0.0
        rows: dict[int, dict[int, Fraction]] = {}
        rhs: dict[int, Any] = {}
        for i in live:
            row: dict[int, Fraction] = {}
            const: Any = self.reward(i, policy[i]) if self.reward else Fraction(0)
            for p, j in chain.choices[i][policy[i]].outcomes:
                if j in live:
                    row[j] = row.get(j, Fraction(0)) + p
                elif j not in unknown:
                    const += p * (Fraction(self.fixed[j]) if self.exact else self.fixed[j])
            rows[i], rhs[i] = row, const
        solved: dict[int, Any] = _solve_exact(rows, rhs) if self.exact else _solve_float(rows, rhs)
        return {**self.fixed, **dict.fromkeys(unknown - live, zero), **solved}

    def optimise(self, objective: Objective) -> dict[int, Number]:
        """Policy iteration, seeded by each state's first choice, switching on strict gains."""
        if not self.unknown:
            return self.fixed
        policy = dict.fromkeys(self.unknown, 0)
        better = max if objective == "max" else min
        tol = 0 if self.exact else 1e-12
        for _ in range(10_000):
            checkpoint(0, None, unit="policy iterations")
            values = self.evaluate(policy)
            changed = False
            for i in self.unknown:
                scores = [self._q(values, i, c) for c in range(len(self.chain.choices[i]))]
                best, current = better(scores), scores[policy[i]]
                if (best - current if objective == "max" else current - best) > tol:
                    policy[i] = scores.index(best)
                    changed = True
            if not changed:
                return values
        raise MarkovError("policy iteration did not converge")

    def _q(self, values: dict[int, Number], i: int, c: int) -> Any:
        total: Any = self.reward(i, c) if self.reward else 0
        for p, j in self.chain.choices[i][c].outcomes:
            total += p * values[j]
        return total


def _policy_reach(chain: Chain, policy: dict[int, int], unknown: set[int]) -> set[int]:
    """Unknown states from which, under ``policy``, a state outside ``unknown`` is reachable."""
    preds: dict[int, list[int]] = {}
    frontier = []
    for i in unknown:
        for _, j in chain.choices[i][policy[i]].outcomes:
            preds.setdefault(j, []).append(i)
            if j not in unknown:
                frontier.append(i)
    seen = set(frontier)
    while frontier:
        j = frontier.pop()
        for i in preds.get(j, ()):
            if i not in seen:
                seen.add(i)
                frontier.append(i)
    return seen


def _initial_value(chain: Chain, values: dict[int, Number]) -> Number:
    total: Any = 0
    for p, i in chain.initial:
        total += p * values[i]
    result: Number = total
    return result


def probability(
    chain: Chain, target: Iterable[int], *, objective: Objective = "min", exact: bool | None = None
) -> Number:
    """P(eventually target) from the initial distribution; ``objective`` over schedulers."""
    goal = frozenset(target)
    exact = chain.states <= EXACT_LIMIT if exact is None else exact
    reach = _can_reach(chain, goal, every_choice=objective == "min")
    fixed: dict[int, Number] = dict.fromkeys(goal, Fraction(1) if exact else 1.0)
    fixed.update(
        dict.fromkeys(
            (i for i in range(chain.states) if i not in reach), Fraction(0) if exact else 0.0
        )
    )
    unknown = {i for i in reach if i not in goal}
    return _initial_value(chain, _Problem(chain, unknown, fixed, exact).optimise(objective))


def expected_reward(
    chain: Chain,
    target: Iterable[int],
    reward: Callable[[Any, Action], Any],
    *,
    objective: Objective = "max",
    exact: bool | None = None,
) -> Number:
    """Expected reward accumulated until the target: ``reward(view, action)`` is paid each
    time ``action`` is taken in a state with ``view``. Infinite when some scheduler can miss
    the target (``objective="max"``); an error for ``"min"`` then, as the minimum is over
    the schedulers that do reach it."""
    goal = frozenset(target)
    exact = chain.states <= EXACT_LIMIT if exact is None else exact
    sure = probability(chain, goal, objective="min", exact=exact)
    if (sure != 1) if exact else (sure < 1 - FLOAT_TOLERANCE):
        if objective == "max":
            return float("inf")
        raise MarkovError("some scheduler misses the target: ask for objective='max' (infinite)")
    views: dict[int, Any] = {}

    def pay(i: int, c: int) -> Fraction:
        if i not in views:
            views[i] = chain.model.view(chain.keys[i])
        return Fraction(reward(views[i], chain.choices[i][c].action))

    reach = _can_reach(chain, goal, every_choice=False)
    fixed: dict[int, Number] = dict.fromkeys(goal, Fraction(0) if exact else 0.0)
    unknown = {i for i in reach if i not in goal}
    return _initial_value(chain, _Problem(chain, unknown, fixed, exact, pay).optimise(objective))


def bounded_probability(
    chain: Chain, target: Iterable[int], steps: int, *, objective: Objective = "min"
) -> Fraction:
    """P(target within ``steps`` transitions), exactly, by ``steps`` rounds of backup."""
    goal = frozenset(target)
    values = {i: Fraction(int(i in goal)) for i in range(chain.states)}
    better = max if objective == "max" else min
    for _ in range(steps):
        new = {}
        for i in range(chain.states):
            row = chain.choices[i]
            if i in goal or not row:
                new[i] = values[i]
                continue
            new[i] = better(sum((p * values[j] for p, j in ch.outcomes), Fraction(0)) for ch in row)
        values = new
    return Fraction(_initial_value(chain, dict(values)))


# -- fairness -------------------------------------------------------------------------------
def _end_components(chain: Chain, states: set[int]) -> list[tuple[set[int], dict[int, list[int]]]]:
    """Maximal end components inside ``states``: (states, the choices that stay inside)."""
    alive = set(states)
    allowed = {i: list(range(len(chain.choices[i]))) for i in alive}

    def stays(v: int, c: int, inside: Callable[[int], bool]) -> bool:
        return all(inside(j) for _, j in chain.choices[v][c].outcomes)

    while True:
        changed = False
        for v in alive:
            kept = [c for c in allowed[v] if stays(v, c, alive.__contains__)]
            changed |= kept != allowed[v]
            allowed[v] = kept
        comps = strongly_connected(
            alive, lambda v: [j for c in allowed[v] for _, j in chain.choices[v][c].outcomes]
        )
        comp_of = {v: n for n, comp in enumerate(comps) for v in comp}
        for v in alive:
            mine = comp_of[v]
            kept = [
                c
                for c in allowed[v]
                if all(comp_of.get(j) == mine for _, j in chain.choices[v][c].outcomes)
            ]
            changed |= kept != allowed[v]
            allowed[v] = kept
        dead = {v for v in alive if not allowed[v]}
        alive -= dead
        if not changed and not dead:
            return [(set(comp), {v: allowed[v] for v in comp}) for comp in comps]


def fair_avoidance(chain: Chain, target: Iterable[int]) -> set[int] | None:
    """States of a weakly fair end component that avoids the target and is reachable without
    passing through it, or None: then every weakly fair scheduler reaches the target with
    probability 1. A state without actions counts as an end component (it stutters).

    On a symmetry quotient the question is answered on the real states of the part of the
    model that avoids the target (which costs what exploring that part unreduced costs): a
    fairness class enabled in every orbit need not be the same real class in every state, so
    the quotient alone can both miss and invent fair end components. The states returned are
    then the orbit representatives of the real component found.
    """
    goal = frozenset(target)
    if chain.symmetry is not None and not chain.is_dtmc:
        # (A Markov chain has no scheduler to be fair or not: its quotient is exact, since
        # lumping preserves the probability of reaching a symmetric target.)
        real, mapping = _lift_avoiding(chain, goal)
        found = fair_avoidance(real, frozenset(i for i, q in enumerate(mapping) if q in goal))
        return None if found is None else {mapping[i] for i in found}
    region, todo = set(), [i for _, i in chain.initial if i not in goal]
    region.update(todo)
    while todo:
        v = todo.pop()
        for ch in chain.choices[v]:
            for _, j in ch.outcomes:
                if j not in goal and j not in region:
                    region.add(j)
                    todo.append(j)
    for v in region:
        if not chain.choices[v]:
            return {v}
    for states, kept in _end_components(chain, region):
        always: set[Hashable] | None = None
        taken: set[Hashable] = set()
        for v in states:
            en = {ch.fairness for ch in chain.choices[v] if ch.fairness is not None}
            always = en if always is None else always & en
            taken.update(chain.choices[v][c].fairness for c in kept[v])
        if not (always or set()) - taken:
            return states
    return None


def _lift_avoiding(chain: Chain, goal: frozenset[int]) -> tuple[Chain, list[int]]:
    """The real MDP of the states reachable without entering ``goal`` (goal states kept as
    absorbing boundary), and for each real state the index of its orbit in ``chain``."""
    sym, model = chain.symmetry, chain.model
    assert sym is not None
    where = {k: i for i, k in enumerate(chain.keys)}
    keys: list[Any] = []
    ids: dict[Any, int] = {}
    mapping: list[int] = []

    def real(key: Any) -> int:
        if key not in ids:
            orbit = where.get(sym.canonical(key))
            if orbit is None:
                raise MarkovError(
                    "the model's choices are not symmetric: its quotient does not lift"
                )
            ids[key] = len(keys)
            keys.append(key)
            mapping.append(orbit)
        return ids[key]

    initial = [(p, real(chain.keys[i])) for p, i in chain.initial]
    choices: list[list[Choice]] = []
    done = 0
    while done < len(keys):
        key = keys[done]
        row: list[Choice] = []
        if mapping[done] not in goal and key != OVERFLOW:
            for action, branches in model.successors(key):
                merged: dict[int, Fraction] = {}
                for p, k in branches:
                    j = real(k)
                    merged[j] = merged.get(j, Fraction(0)) + p
                row.append(
                    Choice(
                        action,
                        tuple((p, j) for j, p in merged.items()),
                        model.fairness(key, action),
                    )
                )
        choices.append(row)
        done += 1
    return Chain(model, keys, choices, initial), mapping
