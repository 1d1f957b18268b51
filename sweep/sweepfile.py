"""Sweep files: a study, the grid of its configuration values, seeds and limits per cell (TOML).

::

    study = "timeout-table"          # a registered study (sweep.studies)
    description = "the timeout table of docs/findings.md"
    seeds = [0, 1, 2]                # seeded studies only; also "0..999"
    [grid]                           # every field of the study, a value or a list of values
    modules = "2..8"                 # integer ranges A..B
    delay = [1, 2, 3]
    [limits]                         # per cell
    max_seconds = 600                # wall seconds of the cell's run
    max_cpu_seconds = 300            # CPU seconds of the worker process in the cell's run
    max_memory = 4000                # MB resident of the worker running it

The cells are the product of the grid (fields left out take their defaults; an index field's
``"all"`` is every configuration of the cell) times the seeds, run in the grid's order: its
first line varies slowest (put the cheap values first to have them early). Every refusal is one line
naming the file and the field (`SweepError`, exit code 2), before any cell runs.

Examples
--------
>>> sweep = parse('study = "timeout-table"\\n[grid]\\nmodules = "2..3"\\ndelay = 1\\n')
>>> [cell.config for cell in sweep.cells()]
[{'modules': 2, 'delay': 1, 'period': None}, {'modules': 3, 'delay': 1, 'period': None}]
>>> parse('study = "timeout-tables"\\n[grid]\\nmodules = 3\\n')  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
sweep.errors.SweepError: sweep: unknown study 'timeout-tables' (studies: ...)
"""

from __future__ import annotations

import itertools
import json
import math
import tomllib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sweep.errors import SweepError
from sweep.fields import ALL, REQUIRED, Field
from sweep.studies import Study, get

__all__ = ["MAX_CELLS", "Cell", "Limits", "Sweep", "load", "parse"]

MAX_CELLS = 1_000_000
"""The most cells one sweep file may expand to."""

MAX_FILE_CHARS = 1_000_000

_KEYS = ("study", "description", "grid", "seeds", "limits")
_LIMITS = ("max_seconds", "max_memory", "max_cpu_seconds")


@dataclass(frozen=True)
class Limits:
    """Per-cell limits: wall seconds of the run, MB resident of the worker running it, and
    CPU seconds of the worker process in the run (what `sweep.worker` records as
    ``cpu_seconds``: a busy machine stretches a cell's wall time, not its CPU time, so a CPU
    budget stops the same cells on a loaded machine as on a quiet one)."""

    max_seconds: float | None = None
    max_memory: float | None = None
    max_cpu_seconds: float | None = None

    def text(self) -> str:
        """As recorded beside a stopped cell (a cell stopped under other limits runs again).
        ``max_cpu_seconds`` is written only when set, so the rows of files run before it
        existed keep their limits."""
        given = [k for k in _LIMITS if k != "max_cpu_seconds" or self.max_cpu_seconds is not None]
        return ";".join(
            f"{k}={getattr(self, k) if getattr(self, k) is not None else ''}" for k in given
        )


@dataclass(frozen=True)
class Cell:
    """One configuration of a study: its values by field (the seed last) and its key."""

    config: dict[str, Any]

    @property
    def key(self) -> str:
        return json.dumps(self.config, sort_keys=True, separators=(",", ":"))


@dataclass(frozen=True)
class Sweep:
    """A parsed sweep file."""

    name: str
    study: Study
    grid: dict[str, list[Any]]
    seeds: tuple[int, ...]
    limits: Limits
    description: str = ""
    text: str = field(default="", repr=False)

    def cells(self) -> list[Cell]:
        """Every cell, in grid order: the grid's first line varies slowest, then the fields
        left at their defaults, the index fields and the seed innermost."""
        return list(self._cells())

    def _cells(self) -> Iterator[Cell]:
        fields = self.study.fields
        order = list(self.grid)  # the file's order: its first line varies slowest
        fixed = sorted((f for f in fields if f.count is None), key=lambda f: order.index(f.name))
        indexed = [f for f in fields if f.count is not None]
        for values in itertools.product(*(self.grid[f.name] for f in fixed)):
            base = dict(zip((f.name for f in fixed), values, strict=True))
            for config in self._indexed(base, indexed):
                ordered = {f.name: config[f.name] for f in fields}
                for seed in self.seeds if self.study.seeded else (None,):
                    cell = dict(ordered) if seed is None else {**ordered, "seed": seed}
                    yield Cell(cell)

    def _indexed(self, base: dict[str, Any], indexed: list[Field]) -> Iterator[dict[str, Any]]:
        if not indexed:
            yield base
            return
        head, rest = indexed[0], indexed[1:]
        assert head.count is not None
        count = head.count(base)
        values = self.grid[head.name]
        every = any(v is ALL for v in values)
        chosen: list[Any] = [None] if any(v is None for v in values) else []
        chosen += list(range(count)) if every else [v for v in values if v is not None]
        for value in chosen:
            if value is not None and value >= count:
                raise SweepError(
                    f"{self.name}: grid: {head.name} {value} is out of range: "
                    f"{_others(base)} have {count} (0..{count - 1})"
                )
            yield from self._indexed({**base, head.name: value}, rest)


def _others(config: Mapping[str, Any]) -> str:
    return ", ".join(f"{k} {v}" for k, v in config.items())


def load(path: Path) -> Sweep:
    """Read and check the sweep file at ``path``."""
    try:
        with path.open("rb") as f:
            data = f.read(MAX_FILE_CHARS + 1)
    except OSError as err:
        raise SweepError(f"{path}: cannot read the sweep file ({err.strerror or err})") from None
    if len(data) > MAX_FILE_CHARS:
        raise SweepError(f"{path}: longer than {MAX_FILE_CHARS:,} bytes: not a sweep file")
    try:
        text = data.decode()
    except UnicodeDecodeError:
        raise SweepError(f"{path}: not UTF-8 text: not a sweep file") from None
    return parse(text, name=str(path))


def parse(text: str, *, name: str = "sweep") -> Sweep:
    """Check the TOML ``text`` of a sweep file (``name`` starts every message)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise SweepError(f"{name}: not valid TOML ({err})") from None
    try:
        return _sweep(data, text, name)
    except SweepError as err:
        message = str(err)
        raise SweepError(message if message.startswith(name) else f"{name}: {message}") from None


def _sweep(data: dict[str, Any], text: str, name: str) -> Sweep:
    unknown = [k for k in data if k not in _KEYS]
    if unknown:
        raise SweepError(f"unknown key {unknown[0]!r} (keys: {', '.join(_KEYS)})")
    if "study" not in data:
        raise SweepError('no study: name one (study = "timeout-table")')
    study = get(data["study"])
    description = data.get("description", "")
    if not isinstance(description, str):
        raise SweepError("description must be a string")
    grid_data = data.get("grid")
    if grid_data is None:
        raise SweepError(f"no [grid]: give values for {_required(study)}")
    if not isinstance(grid_data, dict):
        raise SweepError("grid must be a table ([grid] with a line per field)")
    if not grid_data:
        raise SweepError(f"grid is empty: give values for {_required(study)}")
    grid: dict[str, list[Any]] = {}
    for key, raw in grid_data.items():
        f = study.field(key)
        if f is None:
            raise SweepError(
                f"grid: unknown field {key!r} of study {study.name} "
                f"(fields: {', '.join(x.name for x in study.fields)})"
            )
        grid[key] = _values(f, raw)
    for f in study.fields:
        if f.name not in grid:
            if f.default is REQUIRED:
                raise SweepError(f"grid: no value for {f.name} ({f.describe()})")
            grid[f.name] = [None] if f.default is None else _values(f, f.default)
    seeds = _seeds(study, data.get("seeds"))
    limits = _limits(data.get("limits"))
    sweep = Sweep(name, study, grid, seeds, limits, description, text)
    count = 1
    for f in study.fields:
        if f.count is None:
            count *= len(grid[f.name])
    if count * len(seeds) > MAX_CELLS:
        raise SweepError(f"the grid has more than {MAX_CELLS:,} cells: split it")
    cells = sweep.cells()
    if not cells:
        indexed = ", ".join(f.name for f in study.fields if f.count is not None)
        raise SweepError(f"the grid has no cells: {indexed} has no value for the others given")
    if len(cells) > MAX_CELLS:
        raise SweepError(f"the grid has {len(cells):,} cells, more than {MAX_CELLS:,}: split it")
    if study.validate is not None:
        for cell in cells:
            reason = study.validate(cell.config)
            if reason is not None:
                raise SweepError(f"grid: {reason}")
    return sweep


def _values(f: Field, raw: object) -> list[Any]:
    try:
        return f.values(raw)
    except SweepError as err:
        raise SweepError(f"grid: {err}") from None


def _required(study: Study) -> str:
    return ", ".join(f.name for f in study.fields if f.default is REQUIRED)


def _seeds(study: Study, raw: object) -> tuple[int, ...]:
    if raw is None:
        return (0,) if study.seeded else ()
    if not study.seeded:
        raise SweepError(f"seeds: study {study.name} takes no seeds (it is not random)")
    seed = Field("seeds", "int", "seeds", low=0, high=2**32 - 1)
    values = seed.values(raw)
    if len(set(values)) != len(values):
        raise SweepError("seeds: a seed is given twice")
    return tuple(values)


def _limits(raw: object) -> Limits:
    if raw is None:
        return Limits()
    if not isinstance(raw, dict):
        raise SweepError(f"limits must be a table ([limits] with {', '.join(_LIMITS)})")
    unknown = [k for k in raw if k not in _LIMITS]
    if unknown:
        raise SweepError(f"limits: unknown limit {unknown[0]!r} (limits: {', '.join(_LIMITS)})")
    values: dict[str, float] = {}
    for key, value in raw.items():
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise SweepError(f"limits: {key} must be a number, got {value!r}")
        if not math.isfinite(value) or value <= 0:
            raise SweepError(f"limits: {key} must be a positive finite number, got {value}")
        values[key] = float(value)
    if values.get("max_memory", 100.0) < 100:
        raise SweepError(
            f"limits: max_memory is MB resident of a worker (about 100 MB idle), "
            f"got {values['max_memory']:g}"
        )
    return Limits(**values)
