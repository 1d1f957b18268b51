"""The base of the scenario configurations (`SimConfig`, `setting`) and the limits they share.

A field of a scenario configuration is declared once with `setting` (its default, help, bounds
or choices, its flag); `SimConfig` adds to `protocol.config.Config` the modules' parameters
and the program's fields as tables, and ranges that say what lies beyond them. The
configurations themselves are `sim.scenarios.roll_config` and `sim.scenarios.program_configs`,
gathered in `sim.scenarios.configs`. Nothing here loads pybullet.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal, Self

from kinematics.turning import GAMMA_LIMIT
from protocol.config import Config, ConfigError, Option
from sim.scenarios.config import (
    ScenarioError,
)

__all__ = [
    "BREAK_FORCE",
    "CURL_SECONDS",
    "FALLEN_HOLD",
    "FAULTS",
    "LOSS",
    "MAX_BEND",
    "MAX_CURL_SECONDS",
    "MAX_GAMMA",
    "MAX_PLANNED",
    "MAX_TURN_SECONDS",
    "REBOOTS",
    "SIDES",
    "TABLES",
    "Lying",
    "SimConfig",
    "even_loop",
    "setting",
]

MAX_PLANNED = 16
"""The largest loop `kinematics.planner` plans for (sizes without a committed plan are planned
on the fly, which takes seconds to minutes)."""
Lying = Literal["left", "right"]
"""The faces a loop or a snake lies on."""
SIDES: tuple[Lying, ...] = ("left", "right")
TABLES = ("printed", "repaired", "planned")
"""`kinematics.plan_files.TABLES`, here because that module loads the planner (a third of a
second, for every ``rolltrack`` command's flags); ``tests/sim/test_scenario_configs.py`` holds
them equal."""
FALLEN_HOLD = 0.25
"""Seconds a module must read the same FALLEN class before the program hears it. Landing
after a push, a module reads the other side for at most 2 control steps (67 ms) in a row (12
pushes measured, ``docs/findings.md``); the program's leader picks its table from the first
FALLEN reading it hears, so without the hold it can run the other side's table."""
FAULTS = ("break", "restart", "restart-leader", "loss-recovery", "loss")
"""The faults of `sim.scenarios.faults`."""
REBOOTS = ("restart", "restart-leader")
"""The faults that reboot a module."""
BREAK_FORCE = 600.0
"""N: above the 402 N of rolling, below the 824 N of the fold-up (measured)."""
LOSS = 0.05
"""The probability that a message is lost, in the lossy faults."""
MAX_BEND = 30.0
"""Largest starting bend of a snake's joint, degrees (beyond, a bent snake may lie on itself)."""
CURL_SECONDS = 2.0
"""Seconds the curl's ramp takes (15°/s for six modules: a tenth of the joints' top speed,
so the ends arrive slowly enough for a latch; `docs/findings.md` measures faster ones)."""
MAX_CURL_SECONDS = 60.0
"""The slowest curl a snake is told, seconds."""
MAX_GAMMA = GAMMA_LIMIT
"""|gamma| beyond this takes a roll joint at 90 +- gamma past SuperBot's [0, 180]."""
MAX_TURN_SECONDS = 600.0
"""Simulated seconds of turning a run may ask for (ten minutes: a loop circles in under one;
a 10-module run with springs is about real time)."""


@dataclass(frozen=True)
class _Range:
    """A number field's range, and the one sentence that refuses a value outside it."""

    low: float | None
    high: float | None
    above: float | None
    says: str

    def admits(self, value: float) -> bool:
        try:
            finite = math.isfinite(value)
        except OverflowError:  # an integer beyond any float
            finite = False
        return (
            finite
            and (self.low is None or value >= self.low)
            and (self.above is None or value > self.above)
            and (self.high is None or value <= self.high)
        )

    def refusal(self, name: str, value: float) -> str:
        if self.says:
            return self.says.format(value=value, low=self.low, high=self.high)
        parts = []
        if self.above is not None:
            parts.append("positive" if self.above == 0 else f"above {self.above:g}")
        if self.low is not None:
            parts.append(f"at least {self.low:g}")
        if self.high is not None:
            parts.append(f"at most {self.high:g}")
        return f"{name} must be {' and '.join(parts or ['finite'])}, got {value}"


def setting(
    default: Any,
    help: str,
    *,
    low: float | None = None,
    high: float | None = None,
    above: float | None = None,
    says: str = "",
    why: str = "",
    choices: tuple[str, ...] = (),
    flag: str | None = None,
    short: str | None = None,
    metavar: str | None = None,
    cli: bool = True,
) -> Any:
    """A field of a `SimConfig`: `protocol.config.option`, and for a number an open lower
    bound ``above`` and ``says``, the sentence (formatted with ``value``, ``low``, ``high``)
    that refuses a value out of range, or not finite, instead of the generic ones."""
    meta = Option(
        help,
        low=low,
        high=high,
        why=why,
        choices=choices,
        flag=flag,
        short=short,
        metavar=metavar,
        cli=cli,
    )
    data: dict[str, Any] = {"option": meta}
    if says or above is not None:
        data["range"] = _Range(low, high, above, says)
    return dataclasses.field(default=default, metadata=data)


@dataclass(frozen=True, kw_only=True)
class SimConfig(Config):
    """Base of the scenarios' configurations: `protocol.config.Config`, raising
    `ScenarioError`, with fields that hold a frozen dataclass (``params``) or a mapping
    (``program``), read from and written as tables."""

    def __post_init__(self) -> None:
        try:
            for name, (kind, _, _) in self.fields().items():
                value = getattr(self, name)
                if isinstance(value, Mapping) and dataclasses.is_dataclass(kind):
                    object.__setattr__(self, name, _table(name, value, kind))
                elif isinstance(value, Mapping):
                    object.__setattr__(self, name, dict(value))  # a copy: the caller's may change
            for f in dataclasses.fields(self):
                limits: _Range | None = f.metadata.get("range")
                value = getattr(self, f.name)
                number = isinstance(value, int | float) and not isinstance(value, bool)
                if limits is not None and number and not limits.admits(value):
                    raise ScenarioError(limits.refusal(f.name, value))
            super().__post_init__()
        except ScenarioError:
            raise
        except ConfigError as err:
            raise ScenarioError(str(err)) from None

    @classmethod
    def fields(cls) -> dict[str, tuple[type, bool, Option]]:
        """`Config.fields`, a mapping's type (``Mapping[str, int]``) as its container."""
        out = {}
        for name, (kind, optional, meta) in super().fields().items():
            origin = typing.get_origin(kind)
            out[name] = (origin if isinstance(origin, type) else kind, optional, meta)
        return out

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], *, where: str = "") -> Self:
        """`Config.from_mapping`, raising `ScenarioError`."""
        try:
            return super().from_mapping(data, where=where)
        except ScenarioError:
            raise
        except ConfigError as err:
            raise ScenarioError(str(err)) from None

    def to_mapping(self) -> dict[str, Any]:
        """`Config.to_mapping`, a dataclass or mapping field as a table."""
        return {name: _plain(value) for name, value in super().to_mapping().items()}


def _table(name: str, value: Mapping[str, Any], kind: type) -> Any:
    """The dataclass ``kind`` that the table ``value`` of field ``name`` describes."""
    known = [f.name for f in dataclasses.fields(kind)]
    for key in value:
        if key not in known:
            raise ScenarioError(f"{name}: unknown field {key!r} (fields: {', '.join(known)})")
    try:
        return kind(**value)
    except (TypeError, ValueError) as err:
        raise ScenarioError(f"{name}: {err}") from None


def _plain(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    return value


def even_loop(modules: int, note: str = "") -> None:
    if modules < 6 or modules % 2:
        raise ScenarioError(f"modules must be even and at least 6{note}, got {modules}")


# -- roll ---------------------------------------------------------------------------------------
