"""A run: a model by name, its configuration and the check, saved, shared and re-run.

What ``rolltrack check --config run.toml`` reads and ``--save-config`` writes, and what every
``--format json`` result records under ``config`` (``rolltrack replay`` rebuilds from it).

Examples
--------
>>> run = RunConfig.from_mapping({"model": "loop", "options": {"modules": 3}})
>>> run.options.modules, run.check.symmetry
(3, False)
>>> print(dump_toml(run.to_mapping()), end="")
model = "loop"
<BLANKLINE>
[options]
modules = 3
numbers = 2
memory = 1
changes = 2
anywhere = false
<BLANKLINE>
[check]
symmetry = false
reduction = "none"
safety_only = false
store = "flat"
core = "auto"
workers = 1
>>> RunConfig.from_mapping({"model": "loop", "options": {"modules": "six"}})
Traceback (most recent call last):
...
protocol.config.ConfigError: [options] of loop: modules needs an integer, got 'six'
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Self

from protocol.checker import Bounds, Result, check
from protocol.config import ConfigError, dump_toml
from specs.config import CheckConfig, ModelConfig
from specs.registry import Built, SpecError, build, get

__all__ = ["RunConfig", "dump_toml"]


@dataclass(frozen=True, kw_only=True)
class RunConfig:
    """A model by name with its configuration, and the check: one saved, re-runnable run."""

    model: str
    options: ModelConfig = field(default_factory=ModelConfig)
    check: CheckConfig = field(default_factory=CheckConfig)

    def __post_init__(self) -> None:
        """The plain common fields (``RunConfig(model="loop")``, or a `ModelConfig` given
        for any model) become the model's own configuration, its fields at their defaults."""
        own = get(self.model).config
        if type(self.options) is ModelConfig and own is not ModelConfig:
            options = own.from_mapping(self.options.to_mapping(), where=f"options of {self.model}")
            object.__setattr__(self, "options", options)

    @classmethod
    def from_mapping(cls, data: Any, *, where: str = "run") -> Self:
        """A run from a parsed file: ``model``, then tables ``[options]`` and ``[check]``."""
        if not isinstance(data, dict):
            raise ConfigError(f"{where} must be a table with model, [options], [check]")
        unknown = sorted(set(data) - {"model", "options", "check"})
        if unknown:
            raise ConfigError(f"{where}: unknown key {unknown[0]!r} (keys: model, options, check)")
        name = data.get("model")
        if not isinstance(name, str):
            raise ConfigError(f"{where}: model needs a model's name, got {name!r}")
        try:
            spec = get(name)
        except SpecError as err:
            raise ConfigError(f"{where}: {err}") from None
        options = spec.config.from_mapping(data.get("options", {}), where=f"[options] of {name}")
        check = CheckConfig.from_mapping(data.get("check", {}), where="[check]")
        return cls(model=name, options=options, check=check)

    def to_mapping(self) -> dict[str, Any]:
        return {
            "model": self.model,
            "options": self.options.to_mapping(),
            "check": self.check.to_mapping(),
        }

    def build(self, *, command: str = "check") -> Built:
        """The model of this run (`specs.registry.build`), with the properties its check
        decides (`CheckConfig.select`: the named ones, the safety ones under safety_only)."""
        built = build(self.model, self.options, command=command, max_states=self.check.max_states)
        chosen = self.check.select(built.properties, model=self.model)
        return replace(built, properties=chosen)

    def run(self, built: Built | None = None) -> Result:
        """Check this run's model (``built``, when already built by `build`) as
        ``rolltrack check`` does: its reductions and limits, the properties `build` chose."""
        built = self.build() if built is None else built
        limits = self.check
        return check(
            built.system,
            built.properties,
            symmetry=limits.symmetry,
            reduction=limits.reduction,
            store=limits.store,
            core=limits.core,
            workers=limits.workers,
            bounds=Bounds(
                max_states=limits.max_states,
                max_seconds=limits.max_seconds,
                max_memory_mb=limits.max_memory,
            ),
        )
