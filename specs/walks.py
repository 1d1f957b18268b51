"""Seeded random walks of a registered model: `WalkConfig` says how many, how long, how drawn.

What ``rolltrack simulate MODEL`` runs (its ``--runs``, ``--length``, ``--seed`` and
``--environment`` are generated from `WalkConfig`), from Python as from the command line:

>>> from specs.registry import build
>>> result = walk(build("election"), WalkConfig(runs=3, length=200, seed=1))
>>> sorted(result.violations)
[]
>>> WalkConfig(runs=100_000, length=1_000)  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
protocol.config.ConfigError: `runs` x `length` must be at most 50,000,000 (about an hour ...
"""

from __future__ import annotations

from dataclasses import dataclass

from protocol.checker.simulate import SimulationResult, simulate
from protocol.config import Config, ConfigError, option
from specs.registry import Built

__all__ = ["MAX_RUNS", "MAX_STEPS", "MAX_WORK", "WalkConfig", "walk"]

MAX_RUNS = 100_000
MAX_STEPS = 1_000_000
MAX_WORK = 50_000_000
"""Most walk steps in all (runs x steps): about an hour of stepping a small model."""


@dataclass(frozen=True, kw_only=True)
class WalkConfig(Config):
    """How many walks, how long, and how each step is drawn."""

    runs: int = option(10, "walks", low=1, high=MAX_RUNS, metavar="R")
    length: int = option(500, "steps per walk", low=1, high=MAX_STEPS, metavar="K")
    seed: int = option(0, "seed of the walks (the same seed, the same walks)", metavar="S")
    environment: float = option(
        0.05,
        "weight of an environment action against 1 for a protocol step",
        low=0,
        high=1000,
        metavar="W",
    )

    def validate(self) -> None:
        if self.runs * self.length > MAX_WORK:
            raise ConfigError(
                f"`runs` x `length` must be at most {MAX_WORK:,} (about an hour of stepping a "
                f"small model), got {self.runs * self.length:,}"
            )


def walk(built: Built, config: WalkConfig | None = None) -> SimulationResult:
    """Random walks of ``built`` judged by its properties (`protocol.checker.simulate`; each
    module's outcome drawn as the step is taken, so big rings are cheap)."""
    config = config or WalkConfig()
    return simulate(
        built.system,
        built.properties,
        runs=config.runs,
        steps=config.length,
        seed=config.seed,
        environment_weight=config.environment,
        sample_outcomes=True,
    )
