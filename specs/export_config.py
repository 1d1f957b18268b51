"""The configuration of each ``rolltrack export`` study: fields, defaults, bounds and refusals.

One frozen dataclass per study of `specs.export` (`protocol.config.Config`, deriving from
`specs.study_config.Limits`), each field declared once with its help, bounds and flag;
``rolltrack export STUDY`` generates its flags from it and `specs.export.study` builds the
study from it in Python. The bounds keep the exported models small enough for exact
arithmetic, here and in Storm:

- `ElectionExportConfig`: Itai-Rodeh election (expected rounds, P(elected within L rounds));
- `RingSizeExportConfig`: Itai-Rodeh ring size (P(final estimate wrong));
- `LoopExportConfig`: the paper's NOTALOOP on a chain of 3 (P(a false loop), how soon);
- `RecoveryExportConfig`: hop-counted recovery under random loss (expected ticks).

`EXPORTS` names them (the ``study`` key of a saved file); `ExportConfig.arguments` are the
keyword arguments of the study's builder (`specs.export.STUDIES`).

Examples
--------
>>> RecoveryExportConfig(loss="1/20").arguments()
{'max_states': 1000000, 'n': 3, 'steps': 2, 'delay': 1, 'loss': Fraction(1, 20)}
>>> ElectionExportConfig(modules=7, ids=2)
Traceback (most recent call last):
...
protocol.config.ConfigError: modules must be at most 6 (the exact chains grow as ids^N), got 7
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from protocol.config import ConfigError, option
from specs.study_config import Catalogue, Limits, require_draws

__all__ = [
    "EXPORTS",
    "ElectionExportConfig",
    "ExportConfig",
    "LoopExportConfig",
    "RecoveryExportConfig",
    "RingSizeExportConfig",
]

_GROW = "the exact chains grow as ids^N"
_FRACTIONS = "one id never elects; the fractions grow"
_LINKS = ("fifo", "unordered")


@dataclass(frozen=True, kw_only=True)
class ExportConfig(Limits):
    """What every export study takes (`Limits`); `arguments` feeds the study's builder."""

    def arguments(self) -> dict[str, Any]:
        """The builder's keyword arguments (`specs.export.STUDIES`): the fields, ``modules``
        as ``n``, ``max_memory`` left to `specs.study_config.bounded`."""
        out = {"n" if k == "modules" else k: getattr(self, k) for k in self.fields()}
        del out["max_memory"]
        return out


def _ring(high: int, why: str) -> int:
    value: int = option(None, "ring size", short="-n", metavar="N", low=2, high=high, why=why)
    return value


def _ids() -> int:
    value: int = option(None, "ids drawn from 1..K", metavar="K", low=2, high=6, why=_FRACTIONS)
    return value


@dataclass(frozen=True, kw_only=True)
class ElectionExportConfig(ExportConfig):
    """``rolltrack export election``: the Itai-Rodeh election's chain (FIFO links) or MDP."""

    modules: int = _ring(6, _GROW)
    ids: int = _ids()
    links: str = option("fifo", "fifo: a Markov chain; unordered: an MDP", choices=_LINKS)
    within: int = option(
        3,
        "P(elected within 1..L)",
        metavar="L",
        low=1,
        high=20,
        why="one reward-bounded query a round",
    )

    def validate(self) -> None:
        require_draws(self.modules, self.ids, self.max_states)


@dataclass(frozen=True, kw_only=True)
class RingSizeExportConfig(ExportConfig):
    """``rolltrack export ringsize``: the Itai-Rodeh ring size's chain (FIFO links) or MDP."""

    modules: int = _ring(6, _GROW)
    ids: int = _ids()
    links: str = option("fifo", "fifo: a Markov chain; unordered: an MDP", choices=_LINKS)

    def validate(self) -> None:
        require_draws(self.modules, self.ids, self.max_states)


@dataclass(frozen=True, kw_only=True)
class LoopExportConfig(ExportConfig):
    """``rolltrack export loop``: NOTALOOP on a chain of 3, an MDP over delivery times."""

    reading: str = option("paper", "the paper, or every fix", choices=("paper", "fixed"))
    numbers: int = option(
        2, "random numbers 1..R", metavar="R", low=2, high=6, why="the chain of 3 grows with R"
    )
    extra: int = option(
        0, "ticks added to T", metavar="E", low=0, high=20, why="the model grows with T"
    )


@dataclass(frozen=True, kw_only=True)
class RecoveryExportConfig(ExportConfig):
    """``rolltrack export recovery``: the fixed reading's recovery, each message lost with
    probability ``loss`` (an MDP over delivery times)."""

    modules: int = option(
        3,
        "ring size",
        short="-n",
        metavar="N",
        low=2,
        high=4,
        why="the lossy model grows fast with N",
    )
    steps: int = option(
        2,
        "steps of the table",
        metavar="K",
        low=1,
        high=4,
        why="the lossy model grows with the steps",
    )
    delay: int = option(
        1,
        "delivery deadline",
        metavar="D",
        low=0,
        high=2,
        why="every message in flight carries its age",
    )
    loss: Fraction = option(  # noqa: RUF009 (a Fraction is immutable)
        Fraction(1, 10), "loss probability, e.g. 1/10", metavar="P"
    )

    def validate(self) -> None:
        if not 0 <= self.loss < 1:
            raise ConfigError(f"loss must be at least 0 and below 1, got {self.loss}")


EXPORTS = Catalogue(
    "study",
    {
        "election": ElectionExportConfig,
        "ringsize": RingSizeExportConfig,
        "loop": LoopExportConfig,
        "recovery": RecoveryExportConfig,
    },
)
"""The ``export`` studies by name; a record's ``study`` key names one."""
