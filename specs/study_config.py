"""What every study's configuration shares: the limits of its exploration, and its name in a file.

``rolltrack analyze STUDY`` and ``rolltrack export STUDY`` run *studies*, each configured by a
frozen dataclass (`protocol.config.Config`: `specs.analysis_config`, `specs.export_config`)
whose fields are the command's flags. This module holds their common parts:

- `Limits`: ``max_states`` and ``max_memory``, the budgets of an exploration (a study that
  reaches one stops with `protocol.checker.markov.IncompleteError`: exit 3 on the command line);
  `bounded` puts ``max_memory`` in force around the work, from Python as from the command line;
- `require_draws`: a ring of ``modules`` drawing ids from ``1..ids`` all at once has
  ``ids^modules`` first draws, refused before any work when they cannot fit in ``max_states``;
- `Catalogue`: the studies of a command by name, and their *records*: a configuration with
  its study's name (``analysis = "election"``, then the fields), what ``--save-config``
  writes, ``--config`` reads and every ``--format json`` result of ``analyze`` holds under
  ``config``.

Examples
--------
>>> Limits().to_mapping()
{'max_states': 1000000}
>>> Limits(max_states=0)
Traceback (most recent call last):
...
protocol.config.ConfigError: max_states must be at least 1, got 0
>>> require_draws(40, 16, 1_000_000)  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
protocol.config.ConfigError: modules 40 drawing from 1..16 give 16^40 first draws, more than ...
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, replace
from typing import Any

from protocol.config import Config, ConfigError, option
from protocol.guard import Guard, current, guarded
from specs.registry import MAX_STATES, draws_fit

__all__ = ["MAX_STATES", "Catalogue", "Limits", "bounded", "require_draws"]


@dataclass(frozen=True, kw_only=True)
class Limits(Config):
    """The budgets of a study's exploration (its configuration derives from this)."""

    max_states: int = option(
        MAX_STATES,
        f"stop (exit 3) beyond S states (default {MAX_STATES:,})",
        low=1,
        metavar="S",
    )
    max_memory: float | None = option(
        None,
        "stop (exit 3) beyond MB of memory (default: 80%% of the machine's)",
        low=1,
        metavar="MB",
    )


@contextmanager
def bounded(limits: Limits) -> Iterator[None]:
    """Run the block with ``limits.max_memory`` in force: a `protocol.guard.Guard` within the
    caller's (its progress report and time budget kept, the smaller memory budget taken).
    The explorations and solvers underneath poll it and stop, as with ``max_states``."""
    if limits.max_memory is None:
        yield
        return
    outer = current()
    if outer is None:
        guard = Guard(max_memory_mb=limits.max_memory)
    else:
        mine = limits.max_memory
        budget = mine if outer.max_memory_mb is None else min(mine, outer.max_memory_mb)
        guard = replace(outer, max_memory_mb=budget)
    with guarded(guard):
        yield


def require_draws(modules: int, ids: int, max_states: int | None) -> None:
    """Refuse ``modules`` drawing from ``1..ids`` when their first draws outgrow ``max_states``
    (`specs.registry.draws_fit`), naming the fields."""
    if not draws_fit(modules, ids, max_states):
        budget = max(max_states if max_states is not None else MAX_STATES, 1)
        raise ConfigError(
            f"modules {modules} drawing from 1..{ids} give {ids}^{modules} first draws, more "
            f"than `max_states` {budget:,} allows; choose a smaller ring or id range"
        )


@dataclass(frozen=True)
class Catalogue:
    """The studies of one command, by name, and the records that name them.

    A record is a configuration's fields with the study's name under ``key``: a file of one
    reads back to the same configuration (`read`), so a study can be saved, shared and
    re-run.
    """

    key: str
    """The record's key naming the study (``analysis``, ``study``)."""
    configs: Mapping[str, type[Config]]

    def name_of(self, config: Config) -> str:
        """The study ``config`` configures."""
        for name, cls in self.configs.items():
            if type(config) is cls:
                return name
        known = ", ".join(c.__name__ for c in self.configs.values())
        raise ConfigError(f"{type(config).__name__} configures no study here ({known})")

    def record(self, config: Config) -> dict[str, Any]:
        """``config`` as a plain mapping, led by its study's name, then its own fields, then
        the `Limits` it shares (for TOML and JSON)."""
        fields = config.to_mapping()
        shared = {k: fields.pop(k) for k in Limits.fields() if k in fields}
        return {self.key: self.name_of(config), **fields, **shared}

    def fields(self, data: Any, *, name: str, where: str) -> dict[str, Any]:
        """The fields of a record of study ``name`` (its ``key``, when given, must name it),
        unknown ones refused: what a file holds before the typed flags are laid over it."""
        if not isinstance(data, Mapping):
            raise ConfigError(f"{where} must be a table of fields")
        given = data.get(self.key, name)
        if given != name:
            raise ConfigError(f"{where} configures {self.key} {given!r}, not {name!r}")
        rest = {k: v for k, v in data.items() if k != self.key}
        known = self.configs[name].fields()
        for key in rest:
            if key not in known:
                keys = ", ".join([self.key, *known])
                raise ConfigError(f"{where}: unknown field {key!r} (fields: {keys})")
        return rest

    def read(self, data: Any, *, where: str = "record") -> Config:
        """The configuration of a record (its ``key`` names the study)."""
        name = data.get(self.key) if isinstance(data, Mapping) else None
        if not isinstance(name, str) or name not in self.configs:
            known = ", ".join(self.configs)
            raise ConfigError(f"{where}: {self.key} needs one of {known}, got {name!r}")
        fields = self.fields(data, name=name, where=where)
        return self.configs[name].from_mapping(fields, where=where)
