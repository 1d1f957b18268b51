"""The ``rolltrack analyze`` studies as library calls: a configuration in, a result object out.

`analyse` runs the study its configuration configures (`specs.analysis_config`); one function
per study does the same with its own result type:

- `election`: `specs.election_analysis.ElectionAnalysis` (expected rounds, P(within L));
- `ringsize`: `specs.ringsize.ErrorProbability`, or with ``sample`` a
  `specs.ringsize_sampling.ErrorSample`;
- `compose`: `specs.ringsize.ComposedError`;
- `prism_sle`: `specs.prism_sle.SyncAnalysis`;
- `recovery`: `specs.recovery_analysis.RecoveryAnalysis`;
- `ac_loss`: `specs.ac_loss.AcLossAnalysis`.

The configuration was validated when it was made; its ``max_states`` bounds the exploration
and its ``max_memory`` is in force around the work (`specs.study_config.bounded`): a study
stopped by either raises `protocol.checker.markov.IncompleteError` (or
`protocol.guard.BudgetError` in a solver), as ``rolltrack analyze`` exits 3.

Examples
--------
>>> from specs.analysis_config import ElectionAnalysisConfig, PrismSleConfig
>>> analyse(ElectionAnalysisConfig(modules=3, ids=2)).expected_rounds
(Fraction(7, 3), Fraction(7, 3))
>>> analyse(PrismSleConfig(modules=3, ids=2)).expected_rounds
Fraction(4, 3)
"""

from __future__ import annotations

from typing import TYPE_CHECKING, overload

from protocol.election import Rounds
from protocol.network import Order
from specs.analysis_config import (
    AcLossAnalysisConfig,
    AnalysisConfig,
    ComposeAnalysisConfig,
    ElectionAnalysisConfig,
    PrismSleConfig,
    RecoveryAnalysisConfig,
    RingSizeAnalysisConfig,
)
from specs.study_config import bounded

if TYPE_CHECKING:
    from specs.ac_loss import AcLossAnalysis
    from specs.election_analysis import ElectionAnalysis
    from specs.prism_sle import SyncAnalysis
    from specs.recovery_analysis import RecoveryAnalysis
    from specs.ringsize import ComposedError, ErrorProbability
    from specs.ringsize_sampling import ErrorSample

__all__ = ["ac_loss", "analyse", "compose", "election", "prism_sle", "recovery", "ringsize"]


def election(config: ElectionAnalysisConfig) -> ElectionAnalysis:
    """Expected rounds and P(elected within 1..5 rounds) of the Itai-Rodeh election."""
    from specs.election_analysis import analyse_election

    with bounded(config):
        return analyse_election(
            config.modules,
            config.ids,
            rounds=Rounds(config.rounds),
            order=Order(config.links),
            max_states=config.max_states,
        )


def ringsize(config: RingSizeAnalysisConfig) -> ErrorProbability | ErrorSample:
    """P(the final ring-size estimate is wrong): exact, or estimated from ``sample`` runs."""
    with bounded(config):
        if config.sample is not None:
            from specs.ringsize_sampling import sample_error

            seed = 0 if config.seed is None else config.seed
            return sample_error(config.modules, config.ids, runs=config.sample, seed=seed)
        from specs.ringsize import ringsize_error

        order = Order(config.links)
        return ringsize_error(config.modules, config.ids, order=order, max_states=config.max_states)


def compose(config: ComposeAnalysisConfig) -> ComposedError:
    """P(ring size, then election on the learned size, does not end with one leader)."""
    from protocol.checker import Bounds
    from specs.ringsize import composed_error

    with bounded(config):
        return composed_error(
            config.modules,
            config.ids,
            quiet=config.quiet,
            deadline=config.delay,
            bounds=Bounds(max_states=config.max_states),
        )


def prism_sle(config: PrismSleConfig) -> SyncAnalysis:
    """PRISM's synchronous leader election, rebuilt from our automata, solved exactly."""
    from specs.prism_sle import analyse_sync

    with bounded(config):
        return analyse_sync(config.modules, config.ids, max_states=config.max_states)


def recovery(config: RecoveryAnalysisConfig) -> RecoveryAnalysis:
    """The worst-case ticks of recovery, its closed form, and the expected ticks under loss."""
    from specs.recovery_analysis import (
        RecoveryAnalysis,
        expected_ticks,
        worst_formula,
        worst_ticks,
    )

    n, reading, advance = config.modules, config.reading, config.advance_rule
    steps, delay, settle, period = config.steps, config.delay, config.settle, config.period
    worst = worst_ticks(n, reading, advance, steps=steps, delay=delay, period=period, settle=settle)
    formula = worst_formula(
        n, reading, advance, steps=steps, delay=delay, period=period, settle=settle
    )
    timed = None
    if config.loss:
        loss = config.loss
        timed = expected_ticks(
            n, reading, advance, steps=steps, delay=delay, loss=loss, settle=settle
        )
    return RecoveryAnalysis(advance, worst, formula, timed)


def ac_loss(config: AcLossAnalysisConfig) -> AcLossAnalysis:
    """AC on a lossy link: false flips, the time to read a break, three ways."""
    from specs.ac_loss import analyse_ac_loss

    with bounded(config):
        return analyse_ac_loss(
            config.losses,
            period=config.period,
            window=config.ac_window,
            confirm=config.confirm,
            delay=config.delay,
            tick=config.tick,
            storm=config.storm,
            plot=config.plot,
            windows=config.windows,
            max_states=config.max_states,
        )


@overload
def analyse(config: ElectionAnalysisConfig) -> ElectionAnalysis: ...
@overload
def analyse(config: RingSizeAnalysisConfig) -> ErrorProbability | ErrorSample: ...
@overload
def analyse(config: ComposeAnalysisConfig) -> ComposedError: ...
@overload
def analyse(config: PrismSleConfig) -> SyncAnalysis: ...
@overload
def analyse(config: RecoveryAnalysisConfig) -> RecoveryAnalysis: ...
@overload
def analyse(config: AcLossAnalysisConfig) -> AcLossAnalysis: ...
def analyse(
    config: AnalysisConfig,
) -> (
    ElectionAnalysis
    | ErrorProbability
    | ErrorSample
    | ComposedError
    | SyncAnalysis
    | RecoveryAnalysis
    | AcLossAnalysis
):
    """The result of the study ``config`` configures (see the module's list)."""
    if isinstance(config, ElectionAnalysisConfig):
        return election(config)
    if isinstance(config, RingSizeAnalysisConfig):
        return ringsize(config)
    if isinstance(config, ComposeAnalysisConfig):
        return compose(config)
    if isinstance(config, PrismSleConfig):
        return prism_sle(config)
    if isinstance(config, RecoveryAnalysisConfig):
        return recovery(config)
    if isinstance(config, AcLossAnalysisConfig):
        return ac_loss(config)
    raise TypeError(f"{type(config).__name__} configures no analysis (see specs.analysis_config)")
