"""The models behind the exact numbers of `docs/findings.md`, exported for other tools.

Each *study* builds the explored Markov chain or MDP exactly as its analysis does, names the
states its questions are about (labels) and what it counts (reward models), and states each
question twice: as Storm's PCTL formula and as our engine's answer. `rolltrack export`
writes the model (DRN, PRISM explicit, DOT, JSON); with ``--storm`` it also asks Storm and
prints both answers side by side (exit 1 when they differ).

- ``election``: Itai-Rodeh election; expected rounds (1 + the rounds reward until one leader),
  P(elected within L rounds) as reward-bounded reachability; min and max over schedulers on
  non-FIFO links.
- ``ringsize``: P(the final estimate is wrong), min and max over schedulers.
- ``loop``: the paper's NOTALOOP on a chain of 3: P(a false loop) and the expected ticks
  until it, fastest and slowest schedule.
- ``recovery``: hop-counted recovery with each message lost with probability ``loss``:
  P(every module learns the end), expected ticks, fastest and slowest.

Each study is configured by a `specs.export_config` dataclass (the ``rolltrack export`` flags
are generated from it); `study_of` builds the study a configuration names:

>>> from specs.export_config import RingSizeExportConfig
>>> s = study_of(RingSizeExportConfig(modules=3, ids=2))
>>> s.title, [q.ours for q in s.queries]
('Itai-Rodeh ring size, ring of 3, ids 1..2, fifo links', [Fraction(1, 4)])
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, Literal

from protocol.checker.export import Exported, export
from protocol.checker.markov import Chain, expected_reward, probability
from protocol.checker.rewards import expected_reward_exact, reward_bounded, rewards_of
from specs.export_config import EXPORTS, ExportConfig
from specs.study_config import bounded

__all__ = [
    "STUDIES",
    "Query",
    "Study",
    "compare",
    "election",
    "loop",
    "recovery",
    "ringsize",
    "study_of",
]

Number = Fraction | float
Objective = Literal["min", "max"]

TOLERANCE = 1e-9
"""How close two numbers must be when one of them is floating point."""


@dataclass(frozen=True)
class Query:
    """One question: its name, Storm's formula, our answer, and what Storm's answer needs
    added (expected rounds count the first round, which no action pays)."""

    name: str
    formula: str
    ours: Number
    offset: int = 0


@dataclass(frozen=True)
class Study:
    """An exported model with the questions asked of it."""

    title: str
    model: Exported
    queries: tuple[Query, ...]


def _one_or_both(one: bool) -> tuple[tuple[str, str, Objective], ...]:
    """(suffix of the query name, Storm's min/max, our objective) for a chain (one scheduler:
    either objective) or both ends of an MDP."""
    if one:
        return (("", "", "min"),)
    return ((" (min)", "min", "min"), (" (max)", "max", "max"))


# -- studies -------------------------------------------------------------------------------------
def election(
    n: int,
    ids: int,
    *,
    links: str = "fifo",
    rounds: str = "numbers",
    within: int = 3,
    max_states: int | None = None,
    exact: bool | None = None,
) -> Study:
    from protocol.election import Rounds
    from protocol.network import Order
    from specs.election import elected
    from specs.election_analysis import election_chain, round_reward

    chain, _, one = election_chain(
        n, ids, rounds=Rounds(rounds), order=Order(links), max_states=max_states
    )
    target = chain.states_where(elected)
    paid = rewards_of(chain, round_reward)
    queries: list[Query] = []
    for suffix, m, objective in _one_or_both(one):
        # one scheduler's chain: the analysis' exact elimination (a round at a time)
        ours = 1 + (
            expected_reward_exact(chain, target, paid)
            if one
            else expected_reward(chain, target, round_reward, objective=objective, exact=exact)
        )
        formula = f'R{{"rounds"}}{m}=? [F "elected"]'
        queries.append(Query(f"expected rounds{suffix}", formula, ours, 1))
    for suffix, m, objective in _one_or_both(one):
        values = reward_bounded(chain, target, paid, within - 1, objective=objective)
        for b, value in enumerate(values):
            formula = f'P{m}=? [F{{"rounds"}}<={b} "elected"]'
            queries.append(Query(f"P(elected within {b + 1} rounds){suffix}", formula, value))
    title = f"Itai-Rodeh election, ring of {n}, ids 1..{ids}, {links} links, rounds {rounds}"
    model = export(chain, {"elected": target}, {"rounds": paid})
    return Study(title, model, tuple(queries))


def ringsize(
    n: int,
    ids: int,
    *,
    links: str = "fifo",
    max_states: int | None = None,
    exact: bool | None = None,
) -> Study:
    from protocol.network import Order
    from specs.ringsize import ringsize_chain, wrong_final_estimate

    chain, _, one = ringsize_chain(n, ids, order=Order(links), max_states=max_states)
    wrong = chain.states_where(wrong_final_estimate(n))
    queries = [
        Query(
            f"P(final estimate wrong){suffix}",
            f'P{m}=? [F "wrong"]',
            probability(chain, wrong, objective=objective, exact=exact),
        )
        for suffix, m, objective in _one_or_both(one)
    ]
    title = f"Itai-Rodeh ring size, ring of {n}, ids 1..{ids}, {links} links"
    return Study(title, export(chain, {"wrong": wrong}), tuple(queries))


def _tick(view: Any, action: Any) -> int:
    return 1 if action.kind == "tick" else 0


def _timed(
    chain: Chain, target: frozenset[int], label: str, what: str, exact: bool | None
) -> list[Query]:
    """P(reaching ``target``) at worst, and the expected ticks until it, both ends."""
    sure = probability(chain, target, objective="min", exact=exact)
    queries = [Query(f"P({what}) (min)", f'Pmin=? [F "{label}"]', sure)]
    # where some schedule misses the target the slowest expectation is infinite and the
    # fastest is over the schedules that reach it, which our engine does not compute
    certain = sure == 1 if isinstance(sure, Fraction) else sure > 1 - TOLERANCE
    objectives: tuple[Objective, ...] = ("min", "max") if certain else ("max",)
    for objective in objectives:
        ours = expected_reward(chain, target, _tick, objective=objective, exact=exact)
        formula = f'R{{"ticks"}}{objective}=? [F "{label}"]'
        queries.append(Query(f"expected ticks to {what} ({objective})", formula, ours))
    return queries


def loop(
    *,
    numbers: int = 2,
    extra: int = 0,
    reading: str = "paper",
    max_states: int | None = None,
    exact: bool | None = None,
) -> Study:
    from protocol.checker import Bounds, explore
    from protocol.checker.markov import chain_of
    from specs.loop import chain, hormone_system, loop_properties
    from specs.loop_params import LoopParams, Reading, hormone

    base = LoopParams.smallest(3, delay=1)
    params = base.but(numbers=numbers, timeout=base.timeout + extra)
    system = hormone_system(chain(3), hormone(Reading(reading), params), delay=1)
    mdp = chain_of(explore(system, edges=False, bounds=Bounds(max_states=max_states)))
    no_false_loop = loop_properties()[0]
    false_loop = mdp.states_where(lambda v: not no_false_loop(v))
    title = f"NOTALOOP ({reading} reading) on a chain of 3, {params}"
    model = export(mdp, {"false_loop": false_loop}, {"ticks": _tick})
    return Study(title, model, tuple(_timed(mdp, false_loop, "false_loop", "a false loop", exact)))


def recovery(
    n: int = 3,
    *,
    steps: int = 2,
    delay: int = 1,
    loss: Fraction = Fraction(1, 10),
    max_states: int = 1_000_000,
    exact: bool | None = None,
) -> Study:
    from protocol.recovery import Advance
    from specs.recovery_analysis import every_module_ended, lossy_recovery_chain

    chain = lossy_recovery_chain(
        n,
        "fixed",
        Advance.SETTLE,
        steps=steps,
        delay=delay,
        loss=loss,
        retransmit=None,
        max_states=max_states,
    )
    ended = chain.states_where(every_module_ended)
    title = f"hop-counted recovery (fixed), {n} modules, {steps} steps, D={delay}, loss {loss}"
    model = export(chain, {"ended": ended}, {"ticks": _tick})
    return Study(title, model, tuple(_timed(chain, ended, "ended", "every module ends", exact)))


STUDIES: dict[str, Callable[..., Study]] = {
    "election": election,
    "ringsize": ringsize,
    "loop": loop,
    "recovery": recovery,
}
"""Study name -> builder (keyword arguments as the ``rolltrack export`` flags). ``exact``:
our engine's exact rational arithmetic (None: exact up to `markov.EXACT_LIMIT` states, floating
point beyond, as the analyses do)."""


def study_of(config: ExportConfig) -> Study:
    """The study ``config`` configures (`specs.export_config`), built by its builder in
    `STUDIES`, with ``config.max_memory`` in force (`specs.study_config.bounded`)."""
    with bounded(config):
        return STUDIES[EXPORTS.name_of(config)](**config.arguments())


# -- comparison ----------------------------------------------------------------------------------
def agree(ours: Number, theirs: Number) -> bool:
    """Equal: exactly when both are fractions, within `TOLERANCE` otherwise."""
    if isinstance(ours, Fraction) and isinstance(theirs, Fraction):
        return ours == theirs
    if ours == theirs:  # both infinite, or equal
        return True
    return abs(float(ours) - float(theirs)) <= TOLERANCE


def compare(study: Study) -> list[tuple[Query, Number, bool]]:
    """Ask Storm every question of ``study``: (query, Storm's answer with the offset, agrees)."""
    from protocol.checker.export import to_drn
    from protocol.checker.storm import solve

    formulas = [q.formula for q in study.queries]
    for name, states in study.model.labels.items():
        if not states:  # DRN declares a label only by a state carrying it
            formulas = [f.replace(f'"{name}"', "false") for f in formulas]
    answers = solve(to_drn(study.model, study.title), formulas)
    out = []
    for q, value in zip(study.queries, answers, strict=True):
        theirs = value + q.offset
        out.append((q, theirs, agree(q.ours, theirs)))
    return out
