"""The configuration fields of a study: their type, range and the words a sweep file may use.

A grid entry is a value or a list of values. Integer fields also take ``"A..B"`` (every integer
from A to B), choice fields ``"all"`` (every choice), text fields any short string (taken as
it is: the study reads it), and index fields (`Field.count`: the
configurations of an enumeration) ``"all"``, resolved per cell once the other fields are known.
A field may name special words (``"smallest"``, ``"default"``, ``"elected"``) that stand for a
value of the study's own (None). Every refusal is one line that names the field.

Examples
--------
>>> modules = Field("modules", "int", "ring size", low=2, high=10)
>>> modules.values("3..5")
[3, 4, 5]
>>> modules.values([11])
Traceback (most recent call last):
...
sweep.errors.SweepError: modules must be at most 10, got 11
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

from sweep.errors import SweepError

__all__ = ["ALL", "MAX_VALUES", "REQUIRED", "Field", "Kind"]

Kind = Literal["int", "float", "bool", "choice", "index", "text"]

MAX_VALUES = 100_000
"""The most values one grid entry expands to (a range ``"0..99999"``)."""

MAX_TEXT = 200
"""The longest text value of a ``text`` field (it is part of every cell's key)."""

_RANGE = re.compile(r"^\s*(-?\d+)\s*\.\.\s*(-?\d+)\s*$")


class _Marker:
    def __init__(self, name: str) -> None:
        self.name = name

    def __repr__(self) -> str:
        return self.name


ALL: Any = _Marker("ALL")
"""An index field's ``"all"``: every configuration, resolved once the cell's others are known."""

REQUIRED: Any = _Marker("REQUIRED")
"""The default of a field the grid must give."""


@dataclass(frozen=True)
class Field:
    """One configuration field of a study."""

    name: str
    kind: Kind
    help: str
    low: float | None = None
    high: float | None = None
    why: str = ""
    """What lies beyond ``high`` (said when a value is refused)."""
    choices: tuple[str, ...] = ()
    words: Mapping[str, Any] = field(default_factory=dict)
    """Special words and the values they stand for (``{"smallest": None}``)."""
    default: Any = REQUIRED
    count: Callable[[Mapping[str, Any]], int] | None = None
    """An index field: how many configurations a cell with these other values has."""

    def describe(self) -> str:
        """The field in one line (for ``rolltrack sweep run --help`` and errors)."""
        if self.kind == "choice":
            kind = " | ".join(self.choices)
        elif self.kind == "index":
            kind = "index, or all"
        else:
            kind = self.kind
            if self.low is not None or self.high is not None:
                kind += f" {_num(self.low)}..{_num(self.high)}"
        words = "".join(f" | {w}" for w in self.words)
        return f"{self.name} ({kind}{words}): {self.help}"

    def values(self, raw: object) -> list[Any]:
        """The values of a grid entry (a value or a list), each checked."""
        items = raw if isinstance(raw, list) else [raw]
        if not items:
            raise SweepError(f"{self.name} is an empty list: give at least one value")
        out: list[Any] = []
        for item in items:
            out.extend(self._expand(item))
            if len(out) > MAX_VALUES:
                raise SweepError(f"{self.name} expands to more than {MAX_VALUES:,} values")
        return out

    def _expand(self, item: object) -> list[Any]:
        if isinstance(item, str) and item in self.words:
            return [self.words[item]]
        if self.kind == "choice":
            if item == "all":
                return list(self.choices)
            if isinstance(item, str) and item in self.choices:
                return [item]
            raise SweepError(
                f"{self.name} must be one of {', '.join(self.choices)} (or all), got {_show(item)}"
            )
        if self.kind == "text":
            if isinstance(item, str) and len(item) <= MAX_TEXT:
                return [item]
            raise SweepError(
                f"{self.name} must be text of at most {MAX_TEXT} characters, got {_show(item)}"
            )
        if self.kind == "bool":
            if isinstance(item, bool):
                return [item]
            raise SweepError(f"{self.name} must be true or false, got {_show(item)}")
        if self.kind == "index" and item == "all":
            return [ALL]
        if self.kind in ("int", "index"):
            if isinstance(item, str) and (m := _RANGE.match(item)):
                lo, hi = int(m[1]), int(m[2])
                if hi < lo:
                    raise SweepError(f"{self.name} range {item!r} is empty")
                if hi - lo >= MAX_VALUES:
                    raise SweepError(f"{self.name} expands to more than {MAX_VALUES:,} values")
                self._check(lo)
                self._check(hi)
                return list(range(lo, hi + 1))
            if isinstance(item, int) and not isinstance(item, bool):
                self._check(item)
                return [item]
            extra = ", all" if self.kind == "index" else ""
            words = "".join(f", {w}" for w in self.words)
            raise SweepError(
                f"{self.name} must be an integer or a range 'A..B'{extra}{words}, got {_show(item)}"
            )
        # float
        if isinstance(item, int | float) and not isinstance(item, bool):
            value = float(item)
            if not math.isfinite(value):
                raise SweepError(f"{self.name} must be a finite number, got {item}")
            self._check(value)
            return [value]
        words = "".join(f" or {w}" for w in self.words)
        raise SweepError(f"{self.name} must be a number{words}, got {_show(item)}")

    def _check(self, value: float) -> None:
        if self.low is not None and value < self.low:
            raise SweepError(f"{self.name} must be at least {_num(self.low)}, got {_num(value)}")
        if self.high is not None and value > self.high:
            reason = f" ({self.why})" if self.why else ""
            raise SweepError(
                f"{self.name} must be at most {_num(self.high)}{reason}, got {_num(value)}"
            )


def _num(value: float | None) -> str:
    if value is None:
        return ""
    return f"{int(value):,}" if float(value).is_integer() else f"{value:g}"


def _show(item: object) -> str:
    text = repr(item)
    return text if len(text) <= 40 else text[:37] + "..."
