"""Studies over a typed configuration (issue 16): fields read from it, each cell built into it.

A study that runs something with a `protocol.config.Config` (a sim scenario's, an analysis's)
does not restate that configuration's ranges: `Configured.field` makes a sweep `Field` of a
configuration field (its type, help, bounds, choices and default), adding only what a sweep file
spells beyond it (words such as ``"elected"``, an index field's count), and `Configured.build`
turns a cell into the configuration, so every cross-field refusal of the configuration
(an odd loop, Table 3 for another size, a leader out of range, too many sampled runs) is the
sweep's too, checked on every cell before any runs (`refusal`). A sweep field may carry another
name than the configuration's (``runs`` for ``sample``: the name is part of every committed
cell's key); messages then say the sweep's name.

Examples
--------
>>> from dataclasses import dataclass
>>> from protocol.config import Config, option
>>> @dataclass(frozen=True, kw_only=True)
... class Toy(Config):
...     size: int = option(None, "ring size", low=2, high=9)
...     draws: int = option(1, "draws")
...     def validate(self) -> None:
...         if self.draws > self.size:
...             raise ConfigError(f"draws must be at most size, got {self.draws}")
>>> toy = Configured(Toy, renamed={"runs": "draws"})
>>> toy.field("size").values("3..4")
[3, 4]
>>> toy.field("runs").describe()
'runs (int): draws'
>>> toy.refusal({"size": 3, "runs": 5})
'runs must be at most size, got 5'
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar

from protocol.config import Config, ConfigError, options_of
from sweep.fields import REQUIRED, Field, Kind

__all__ = ["Configured"]

C = TypeVar("C", bound=Config)

_KINDS: dict[type, Kind] = {int: "int", float: "float", bool: "bool"}


@dataclass(frozen=True)
class Configured(Generic[C]):
    """How the cells of a study map onto the configuration ``config``."""

    config: type[C]
    renamed: Mapping[str, str] = field(default_factory=dict)
    """Sweep field names that differ from the configuration's: ``{sweep name: its name}``."""

    def name_of(self, name: str) -> str:
        """The configuration field behind the sweep field ``name``."""
        return self.renamed.get(name, name)

    def field(
        self,
        name: str,
        *,
        help: str | None = None,
        words: Mapping[str, Any] | None = None,
        count: Callable[[Mapping[str, Any]], int] | None = None,
        required: bool = False,
    ) -> Field:
        """The sweep field ``name``, as the configuration declares it: its type (an index
        when ``count`` is given), help (unless ``help``), bounds, choices and default (none
        when ``required``: where the configuration's None means another study), with the
        special ``words`` a sweep file may use."""
        kind_of, optional, declared, meta = options_of(self.config)[self.name_of(name)]
        kind: Kind
        if count is not None:
            kind = "index"
        elif meta.choices:
            kind = "choice"
        elif kind_of in _KINDS:
            kind = _KINDS[kind_of]
        else:
            raise TypeError(f"{self.config.__name__}.{name}: a sweep takes no {kind_of} field")
        missing = required or (declared is None and not optional)
        return Field(
            name,
            kind,
            help if help is not None else meta.help.replace("%%", "%"),
            low=meta.low,
            high=meta.high,
            why=meta.why,
            choices=meta.choices,
            words=dict(words or {}),
            default=REQUIRED if missing else declared,
            count=count,
        )

    def build(self, cell: Mapping[str, Any]) -> C:
        """The configuration of ``cell`` (its fields, the seed among them when seeded);
        `ConfigError` naming the sweep's field when the configuration refuses it."""
        try:
            return self.config.from_mapping({self.name_of(k): v for k, v in cell.items()})
        except ConfigError as err:
            raise ConfigError(self._say(str(err))) from None

    def refusal(self, cell: Mapping[str, Any]) -> str | None:
        """Why the configuration refuses ``cell`` (one line naming the field), or None."""
        try:
            self.build(cell)
        except ConfigError as err:
            return str(err)
        return None

    def _say(self, message: str) -> str:
        for sweep_name, name in self.renamed.items():
            message = re.sub(rf"\b{re.escape(name)}\b", sweep_name, message)
        return message
