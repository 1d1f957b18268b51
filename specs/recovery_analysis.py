"""How long recovery takes: worst case over every schedule, and expected under random loss.

- `worst_ticks`: the largest number of ticks, over every schedule of the recovery model
  (`specs.recovery.recovery_system`), from power-up until every module knows recovery has
  ended (`protocol.checker.timing.settling_time`, tight: a run takes exactly that long);
  `worst_formula` is the closed form it is tested against.
- `expected_ticks`: each message is lost with probability ``loss`` on receipt
  (`LossyReceipt`), the leader retransmits every ``retransmit`` ticks (the fixed reading):
  the expected ticks until every module knows recovery has ended, over the schedulers that
  deliver as late or as early as the deadline allows (max and min), and for the paper's
  reading, which cannot retransmit, the probability that recovery ends at all.
- `RecoveryAnalysis`: both, as ``rolltrack analyze recovery`` reports them
  (`specs.analyses.recovery`, configured by `specs.analysis_config.RecoveryAnalysisConfig`).

Examples
--------
>>> from protocol.recovery import Advance
>>> worst_ticks(3, "paper", Advance.RETURN, steps=2, delay=1).bound
7
>>> worst_formula(3, "paper", Advance.RETURN, steps=2, delay=1)
7
"""

from __future__ import annotations

from collections.abc import Hashable
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from protocol.automaton import Automaton, Event, Outcome, Outcomes, Receive
from protocol.checker import Bounds, explore
from protocol.checker.markov import Chain, chain_of, expected_reward, probability
from protocol.checker.model import Action
from protocol.checker.timing import Settling, settling_time
from protocol.recovery import Advance, RecoveryState
from protocol.system import View
from protocol.topology import Port
from specs.recovery import recovery_automaton, recovery_system
from specs.registry import SpecError
from specs.views import layers

__all__ = [
    "LossyReceipt",
    "RecoveryAnalysis",
    "RecoveryTime",
    "every_module_ended",
    "expected_ticks",
    "lossy_recovery_chain",
    "recovery_tick",
    "worst_formula",
    "worst_ticks",
]


def every_module_ended(view: View) -> bool:
    """Every module runs and knows recovery has ended."""
    states = layers(view, RecoveryState)
    return all(r is not None and r.ended for r in states)


def _automaton(
    n: int,
    reading: str,
    advance: Advance,
    *,
    steps: int,
    delay: int,
    period: int | None,
    settle: int,
    retransmit: int | None,
) -> Any:
    d = max(delay, 1)
    return recovery_automaton(
        n,
        steps=steps,
        reading=reading,
        advance=advance,
        period=period if period is not None else (n - 1) * d + 1,
        settle=settle,
        retransmit=retransmit if retransmit is not None else n * d + 1,
    )


def worst_ticks(
    n: int,
    reading: str,
    advance: Advance,
    *,
    steps: int,
    delay: int,
    period: int | None = None,
    settle: int = 1,
    max_states: int = 2_000_000,
) -> Settling:
    """The worst-case ticks from power-up until every module knows recovery ended."""
    recovery = _automaton(
        n,
        reading,
        advance,
        steps=steps,
        delay=delay,
        period=period,
        settle=settle,
        retransmit=None,
    )
    system = recovery_system(n, recovery, delay=delay)
    exp = explore(system, edges=True, bounds=Bounds(max_states=max_states))
    if not exp.complete:
        raise SpecError(f"the recovery model of {n} modules outgrew {max_states:,} states")
    return settling_time(exp, every_module_ended, starts="initial")


def worst_formula(
    n: int,
    reading: str,
    advance: Advance,
    *,
    steps: int,
    delay: int,
    period: int | None = None,
    settle: int = 1,
) -> int:
    """The closed form `worst_ticks` is tested against.

    The leader starts at its first tick (tick 1). A step message takes at most D ticks a
    hop, so it returns to the leader within ``n D`` ticks; the leader is the last to learn
    that recovery ended (it terminates on the final step's return). Timer (a): step k
    leaves at ``1 + k P``, the final one returns ``n D`` later. Return (b): every step is
    one circuit. Settle (c): a circuit plus S ticks. The fixed reading then sends
    `protocol.recovery.Done` round: one circuit more.
    """
    d = delay
    p = period if period is not None else (n - 1) * d + 1
    circuit = n * d
    if advance is Advance.TIMER:
        ticks = 1 + (steps - 1) * p + circuit
    elif advance is Advance.RETURN:
        ticks = 1 + steps * circuit
    else:
        ticks = 1 + steps * (circuit + settle)
    if reading == "fixed":
        ticks += circuit
    return ticks


class LossyReceipt(Automaton[Hashable]):
    """``inner`` on a lossy link: each message is lost on receipt with probability ``loss``
    (only those received on ``port``, if given: one direction of a link)."""

    def __init__(self, inner: Automaton[Any], loss: Fraction, *, port: Port | None = None) -> None:
        if not 0 <= loss < 1:
            raise SpecError(f"the loss probability must be in [0, 1), got {loss}")
        self.inner, self.loss, self.port, self.name = inner, Fraction(loss), port, inner.name

    def initial(self) -> Hashable:
        start: Hashable = self.inner.initial()
        return start

    def reboot(self, state: Hashable) -> Hashable:
        kept: Hashable = self.inner.reboot(state)
        return kept

    def publish(self, state: Hashable) -> Hashable:
        return self.inner.publish(state)

    def describe(self, state: Hashable) -> str:
        return self.inner.describe(state)

    def step(self, state: Hashable, event: Event) -> Outcomes[Hashable]:
        outcomes = self.inner.step(state, event)
        if not isinstance(event, Receive) or self.loss == 0:
            return outcomes
        if self.port is not None and event.port != self.port:
            return outcomes
        kept = tuple(Outcome(o.probability * (1 - self.loss), o.state, o.effects) for o in outcomes)
        lost = Outcome(self.loss, state, ())
        return (lost, *kept)


@dataclass(frozen=True)
class RecoveryTime:
    """Expected ticks until every module knows recovery ended (None: not almost surely)."""

    states: int
    completes: Fraction | float  # P(every module ends), the worst scheduler
    worst: Fraction | float | None  # expected ticks, the slowest scheduler
    best: Fraction | float | None  # expected ticks, the fastest scheduler


@dataclass(frozen=True)
class RecoveryAnalysis:
    """The worst case (`worst_ticks`) with its closed form (`worst_formula`), and, when
    messages are lost, the expected ticks (`expected_ticks`; None without loss)."""

    advance: Advance
    worst: Settling
    formula: int
    timed: RecoveryTime | None = None


def expected_ticks(
    n: int,
    reading: str,
    advance: Advance,
    *,
    steps: int,
    delay: int,
    loss: Fraction,
    settle: int = 1,
    retransmit: int | None = None,
    max_states: int = 1_000_000,
    exact: bool = False,
) -> RecoveryTime:
    """Expected ticks to the end of recovery when each message is lost with ``loss``."""
    chain = lossy_recovery_chain(
        n,
        reading,
        advance,
        steps=steps,
        delay=delay,
        loss=loss,
        settle=settle,
        retransmit=retransmit,
        max_states=max_states,
    )
    target = chain.states_where(every_module_ended)
    completes = probability(chain, target, objective="min", exact=exact)
    if (completes != 1) if exact else completes < 1 - 1e-9:
        return RecoveryTime(chain.states, completes, None, None)
    worst = expected_reward(chain, target, recovery_tick, objective="max", exact=exact)
    best = expected_reward(chain, target, recovery_tick, objective="min", exact=exact)
    return RecoveryTime(chain.states, completes, worst, best)


def recovery_tick(view: View, action: Action) -> int:
    """The reward counting ticks: 1 for a tick, 0 for a delivery."""
    return 1 if action.kind == "tick" else 0


def lossy_recovery_chain(
    n: int,
    reading: str,
    advance: Advance,
    *,
    steps: int,
    delay: int,
    loss: Fraction,
    settle: int = 1,
    retransmit: int | None = None,
    max_states: int = 1_000_000,
) -> Chain:
    """The recovery of ``reading`` with each message lost with ``loss``, as an MDP (the
    scheduler picks delivery times); its target is `every_module_ended`."""
    recovery = _automaton(
        n,
        reading,
        advance,
        steps=steps,
        delay=delay,
        period=None,
        settle=settle,
        retransmit=retransmit,
    )
    system = recovery_system(
        n, recovery, delay=delay, wrap=lambda program: LossyReceipt(program, loss)
    )
    exp = explore(system, bounds=Bounds(max_states=max_states))
    if not exp.complete:
        raise SpecError(f"the lossy recovery model outgrew {max_states:,} states")
    return chain_of(exp)
