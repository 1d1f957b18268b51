"""The configuration of each ``rolltrack analyze`` study: fields, defaults, bounds and refusals.

One frozen dataclass per study (`protocol.config.Config`), each field declared once with its
help, bounds and flag; ``rolltrack analyze STUDY`` generates its flags from it, and
`specs.analyses.analyse` runs it from Python. Every refusal is raised on construction, one
line naming the field, so a script is refused what the command line is:

- `ElectionAnalysisConfig`: Itai-Rodeh election, expected rounds and P(elected within L);
- `RingSizeAnalysisConfig`: Itai-Rodeh ring size, P(final estimate wrong), exactly or (with
  ``sample``) from seeded random runs;
- `ComposeAnalysisConfig`: ring size with a quiet period, then election on the learned size;
- `PrismSleConfig`: PRISM's synchronous leader election case study, with our automata;
- `RecoveryAnalysisConfig`: hop-counted recovery, worst-case and expected ticks;
- `AcLossAnalysisConfig`: AC on a lossy link, false flips and the time to read a break.

The exploring ones derive from `specs.study_config.Limits` (``max_states``, ``max_memory``).
A field declared ``int`` with no default (``modules``) must be given. `ANALYSES` names them
(the ``analysis`` key of a saved file).

Examples
--------
>>> ElectionAnalysisConfig(modules=3, ids=2).to_mapping()
{'max_states': 1000000, 'modules': 3, 'ids': 2, 'links': 'fifo', 'rounds': 'numbers'}
>>> ElectionAnalysisConfig(ids=2)
Traceback (most recent call last):
...
protocol.config.ConfigError: modules needs a value
>>> ElectionAnalysisConfig(modules=3, ids=1)  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
protocol.config.ConfigError: ids 1: with ids 1..1 every module draws the same id every round: ...
>>> ANALYSES.record(PrismSleConfig(modules=3, ids=2))
{'analysis': 'prism-sle', 'modules': 3, 'ids': 2, 'max_states': 1000000}
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

from protocol.bounds import LOSSY_CONFIRM, lossy_window, min_window
from protocol.config import Config, ConfigError, option
from protocol.election import Rounds
from protocol.network import Order
from protocol.recovery import Advance
from specs.config import MAX_DEADLINE, MAX_TICKS
from specs.ringsize_sampling import MAX_IDS, MAX_MODULES, MAX_RUNS
from specs.study_config import Catalogue, Limits, require_draws

__all__ = [
    "ANALYSES",
    "MAX_EXACT_IDS",
    "AcLossAnalysisConfig",
    "AnalysisConfig",
    "ComposeAnalysisConfig",
    "ElectionAnalysisConfig",
    "PrismSleConfig",
    "RecoveryAnalysisConfig",
    "RingSizeAnalysisConfig",
]

MAX_EXACT_IDS = 16
"""Beyond this id range the exact solver's fractions grow too large to finish in minutes."""

_NEVER = (
    "with ids 1..1 every module draws the same id every round: no leader is ever elected "
    "(P = 0, expected rounds infinite)"
)

_LINKS = tuple(o.value for o in Order)


def _ring(help: str = "ring size") -> int:
    """The ``modules`` field of a ring study: given (no default), at least 2."""
    value: int = option(None, help, short="-n", metavar="N", low=2)
    return value


def _exact_ids(ids: int | None) -> None:
    """Refuse the id ranges an exact election analysis cannot answer."""
    if ids == 1:
        raise ConfigError(f"ids 1: {_NEVER}")
    if ids is not None and ids > MAX_EXACT_IDS:
        raise ConfigError(
            f"ids {ids}: the exact analysis takes up to {MAX_EXACT_IDS} ids (its fractions "
            "grow too large beyond); the closed forms in docs/findings.md cover any range"
        )


@dataclass(frozen=True, kw_only=True)
class ElectionAnalysisConfig(Limits):
    """``rolltrack analyze election``: expected rounds and P(elected within L rounds) of the
    Itai-Rodeh election on a ring of ``modules`` (`specs.election_analysis`)."""

    modules: int = _ring()
    ids: int | None = option(None, "ids drawn from 1..K (default N)", metavar="K", low=1)
    links: str = option(
        Order.FIFO.value,
        "fifo (every scheduler gives the same numbers) or unordered (min and max over them)",
        choices=_LINKS,
    )
    rounds: str = option(
        Rounds.NUMBERS.value,
        "send round numbers (Itai-Rodeh) or not (valid on FIFO links only)",
        choices=tuple(r.value for r in Rounds),
    )

    @property
    def id_range(self) -> int:
        """``ids``, resolved: the ring size when not given."""
        return self.modules if self.ids is None else self.ids

    def validate(self) -> None:
        _exact_ids(self.ids)
        if Order(self.links) is Order.UNORDERED and Rounds(self.rounds) is Rounds.NONE:
            raise ConfigError(
                f"rounds none with `links` {self.links}: without round numbers on unordered "
                "links rounds drift apart without bound (the known-buggy variant): rolltrack "
                "check election --variant no-rounds-non-fifo"
            )
        require_draws(self.modules, self.id_range, self.max_states)


@dataclass(frozen=True, kw_only=True)
class RingSizeAnalysisConfig(Limits):
    """``rolltrack analyze ringsize``: P(the final ring-size estimate is wrong), exactly
    (`specs.ringsize.ringsize_error`) or, with ``sample``, estimated from seeded random runs
    for rings too big to explore (`specs.ringsize_sampling.sample_error`)."""

    modules: int = _ring()
    ids: int = option(None, "ids drawn from 1..R", metavar="R", low=1)
    links: str = option(
        Order.FIFO.value,
        "fifo (every scheduler gives the same error) or unordered (min and max over them)",
        choices=_LINKS,
    )
    sample: int | None = option(
        None,
        "estimate from RUNS seeded random runs (95%% interval) instead of exploring",
        low=1,
        metavar="RUNS",
    )
    seed: int | None = option(None, "seed of --sample (default 0)")

    def validate(self) -> None:
        if self.seed is not None and self.sample is None:
            raise ConfigError("seed needs `sample`: it seeds the random runs of `sample`")
        if self.sample is None:
            require_draws(self.modules, self.ids, self.max_states)
            return
        if Order(self.links) is not Order.FIFO:
            raise ConfigError(
                "sample needs fifo links: only there does every scheduler give the same error"
            )
        if self.sample > MAX_RUNS:
            raise ConfigError(
                f"at most {MAX_RUNS:,} runs may be sampled (`sample`; 10 modules run about 60 "
                f"a second: that is hours), got {self.sample:,}"
            )
        if self.modules > MAX_MODULES or self.ids > MAX_IDS:
            raise ConfigError(
                f"sampled runs (`sample`) take rings of up to {MAX_MODULES} modules and "
                f"{MAX_IDS} ids (every draw lists its ids; a run takes about N^3 steps), got "
                f"{self.modules} and {self.ids}"
            )


@dataclass(frozen=True, kw_only=True)
class ComposeAnalysisConfig(Limits):
    """``rolltrack analyze compose``: ring size deciding after ``quiet`` quiet ticks, then the
    election on the learned size; P(it does not end with one leader) (`specs.ringsize`)."""

    modules: int = _ring()
    ids: int = option(None, "ring-size ids drawn from 1..R", metavar="R", low=1)
    quiet: int = option(
        None,
        "quiet ticks to decide",
        metavar="Q",
        low=1,
        high=MAX_TICKS,
        why="a counter each module keeps",
    )
    delay: int = option(
        None,
        "delivery deadline",
        metavar="D",
        low=0,
        high=MAX_DEADLINE,
        why="a message in flight carries its age",
    )

    def validate(self) -> None:
        require_draws(self.modules, self.ids, self.max_states)


@dataclass(frozen=True, kw_only=True)
class PrismSleConfig(Limits):
    """``rolltrack analyze prism-sle``: PRISM's synchronous leader election rebuilt from our
    automata, next to the published value (`specs.prism_sle`)."""

    modules: int = _ring()
    ids: int = option(None, "ids drawn from 1..K", metavar="K", low=1)

    def validate(self) -> None:
        _exact_ids(self.ids)
        require_draws(self.modules, self.ids, self.max_states)


@dataclass(frozen=True, kw_only=True)
class RecoveryAnalysisConfig(Config):
    """``rolltrack analyze recovery``: how long hop-counted recovery takes, the worst case over
    every schedule and the expected ticks when each message is lost with ``loss``
    (`specs.recovery_analysis`)."""

    modules: int = option(None, "ring size", short="-n", metavar="N", low=2, high=16)
    reading: str = option("paper", "the paper, or every fix", choices=("paper", "fixed"))
    advance: str | None = option(
        None,
        "when the leader starts the next step (default: timer for the paper, settle fixed)",
        choices=tuple(a.value for a in Advance),
    )
    steps: int = option(9, "steps (Table 3: 9)", metavar="K", low=1, high=60)
    delay: int = option(1, "delivery deadline", metavar="D", low=0, high=10)
    period: int | None = option(None, "timer ticks (default (N-1)D+1)", metavar="P", low=1)
    settle: int = option(1, "settle ticks", metavar="S", low=0)
    loss: Fraction = option(  # noqa: RUF009 (a Fraction is immutable)
        Fraction(0), "loss probability, e.g. 1/10", metavar="P"
    )
    tick: float = option(1 / 30, "seconds per tick", metavar="SECONDS")

    @property
    def advance_rule(self) -> Advance:
        """``advance``, resolved: the timer for the paper's reading, settle for the fixed."""
        if self.advance is not None:
            return Advance(self.advance)
        return Advance.TIMER if self.reading == "paper" else Advance.SETTLE

    def validate(self) -> None:
        if not 0 <= self.loss < 1:
            raise ConfigError(f"loss must be at least 0 and below 1, got {self.loss}")
        if not self.tick > 0:
            raise ConfigError(f"tick must be positive, got {self.tick}")


MAX_WINDOW = 40
"""The largest AC window studied (the exact chains grow with W; 1 s is 30 ticks)."""


def _loss_list(text: str) -> tuple[Fraction, ...]:
    """``"0,1/100,0.05"`` as fractions, each in [0, 1), or `ConfigError` naming ``loss``."""
    out = []
    for raw in text.split(","):
        word = raw.strip()
        try:
            value = Fraction(word)
        except (ValueError, ZeroDivisionError):
            raise ConfigError(
                f"loss needs fractions such as 1/10 or 0.1, comma-separated, got {word[:40]!r}"
            ) from None
        if not 0 <= value < 1:
            raise ConfigError(f"loss must be at least 0 and below 1, got {word[:40]}")
        out.append(value)
    if len(out) > 12:
        raise ConfigError(f"loss takes at most 12 values, got {len(out)}")
    return tuple(out)


@dataclass(frozen=True, kw_only=True)
class AcLossAnalysisConfig(Limits):
    """``rolltrack analyze ac-loss``: AC on one docked link whose probes are each lost with
    probability ``loss``: P(one decision flips), the expected ticks to a false open and the
    false flips per link per 1,000 hours, the ticks to read a real break; Markov engine,
    closed form and, with ``storm``, Storm (`specs.ac_loss`)."""

    loss: str = option(
        "0,1/100,1/50,1/20,1/10,1/5",
        "loss probabilities, comma-separated (1/10 or 0.1)",
        metavar="P,...",
    )
    period: int = option(1, "AC's probe period P", metavar="P", low=1, high=4)
    window: int | None = option(
        None,
        "AC's window W (default the lossy profile's 12·P + D)",
        metavar="W",
        low=0,
        high=MAX_WINDOW,
        why="the exact chains grow with W; a second is 30 ticks",
    )
    confirm: int = option(
        LOSSY_CONFIRM, "probes k before a missing port reads connected", metavar="K", low=1, high=4
    )
    delay: int = option(
        0,
        "0: every hop takes the same time (the simulator); D: any time up to D (min and max "
        "over schedulers)",
        metavar="D",
        low=0,
        high=2,
        why="each tick of deadline multiplies the states",
    )
    tick: float = option(1 / 30, "seconds per tick", metavar="SECONDS")
    storm: bool = option(False, "ask Storm every question too (exit 1 if it differs)")
    plot: Path | None = option(  # noqa: RUF009 (a Path is immutable)
        None, "draw the trade-off curves (.png)", metavar="FILE"
    )
    max_window: int = option(20, "the plot's largest window", metavar="W", low=2, high=MAX_WINDOW)

    @property
    def losses(self) -> tuple[Fraction, ...]:
        """``loss``, parsed."""
        return _loss_list(self.loss)

    @property
    def ac_window(self) -> int:
        """``window``, resolved: the lossy profile's ``12·P + D`` when not given."""
        return lossy_window(self.period, self.delay) if self.window is None else self.window

    @property
    def windows(self) -> tuple[int, ...]:
        """The plot's windows: ``P + D`` to ``max_window``."""
        return tuple(range(min_window(self.period, self.delay), self.max_window + 1))

    def validate(self) -> None:
        self.losses  # noqa: B018 (refuses a bad list)
        low = min_window(self.period, self.delay)
        if self.ac_window < low:
            raise ConfigError(
                f"window {self.ac_window} is below P + D = {low}: a present link would read "
                "missing without any loss"
            )
        if self.ac_window > MAX_WINDOW:
            raise ConfigError(
                f"window must be at most {MAX_WINDOW} (the default 12·P + D is "
                f"{self.ac_window} here), got {self.ac_window}"
            )
        if not self.tick > 0:
            raise ConfigError(f"tick must be positive, got {self.tick}")
        if self.plot is not None and self.max_window < low:
            raise ConfigError(f"max_window {self.max_window} is below P + D = {low}")
        if self.storm:
            from protocol.checker.storm import available

            if not available():
                raise ConfigError(
                    "storm needs stormpy: pip install 'rolltrack[storm]' (the stormpy wheels)"
                )


AnalysisConfig = (
    ElectionAnalysisConfig
    | RingSizeAnalysisConfig
    | ComposeAnalysisConfig
    | PrismSleConfig
    | RecoveryAnalysisConfig
    | AcLossAnalysisConfig
)
"""The configuration of any ``analyze`` study."""

ANALYSES = Catalogue(
    "analysis",
    {
        "election": ElectionAnalysisConfig,
        "ringsize": RingSizeAnalysisConfig,
        "compose": ComposeAnalysisConfig,
        "prism-sle": PrismSleConfig,
        "recovery": RecoveryAnalysisConfig,
        "ac-loss": AcLossAnalysisConfig,
    },
)
"""The ``analyze`` studies by name; a record's ``analysis`` key names one."""
