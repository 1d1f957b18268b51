"""Typed configurations: frozen dataclasses whose fields carry their own docs, bounds and flags.

A configuration is a frozen dataclass deriving from `Config`. Each field is declared once, with
`option`: its default, a one-line help, and optionally bounds, choices and the command-line
flag that sets it. From that one declaration:

- construction validates every field (type, choices, bounds) and raises `ConfigError` with one
  line that names the field;
- `Config.from_mapping` reads a plain mapping (a parsed TOML or JSON file), refusing unknown
  keys by name, and `Config.to_mapping` writes one back (`None` fields are left out, as TOML has
  no null), so a run can be saved, shared and re-run;
- the command line is generated from it (`protocol.commands.options`): no default is repeated.

Nothing here imports `argparse`: the configuration is the library's, the CLI adapts to it.

Examples
--------
>>> from dataclasses import dataclass
>>> @dataclass(frozen=True, kw_only=True)
... class Toy(Config):
...     size: int = option(3, "ring size", low=1, high=9)
...     name: str | None = option(None, "a label")
>>> Toy(size=4).to_mapping()
{'size': 4}
>>> Toy.from_mapping({"size": 4, "name": "a"})
Toy(size=4, name='a')
>>> Toy(size=12)
Traceback (most recent call last):
...
protocol.config.ConfigError: size must be at most 9, got 12
>>> Toy.from_mapping({"sise": 4})
Traceback (most recent call last):
...
protocol.config.ConfigError: unknown field 'sise' (fields: size, name)
"""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any, Self

__all__ = [
    "Config",
    "ConfigError",
    "Option",
    "dump_toml",
    "load_mapping",
    "option",
    "options_of",
]


class ConfigError(ValueError):
    """A configuration value, key or file that cannot be used, named in one line."""


@dataclass(frozen=True)
class Option:
    """What a field of a `Config` is: its help, bounds, choices and command-line spelling."""

    help: str
    low: float | None = None
    high: float | None = None
    why: str = ""
    """What lies beyond ``high`` (said when a value is refused)."""
    choices: tuple[str, ...] = ()
    flag: str | None = None
    """The long flag (default ``--`` and the name with dashes)."""
    short: str | None = None
    metavar: str | None = None
    cli: bool = True
    """False for fields only a file or the Python API sets."""


def option(
    default: Any,
    help: str,
    *,
    low: float | None = None,
    high: float | None = None,
    why: str = "",
    choices: tuple[str, ...] = (),
    flag: str | None = None,
    short: str | None = None,
    metavar: str | None = None,
    cli: bool = True,
) -> Any:
    """A field of a `Config` (use as the dataclass field's default)."""
    meta = Option(help, low, high, why, choices, flag, short, metavar, cli)
    return dataclasses.field(default=default, metadata={"option": meta})


_SCALARS: dict[type, str] = {
    bool: "true or false",
    int: "an integer",
    float: "a number",
    tuple: "a list of text",
    Fraction: "a fraction such as 1/10 or 0.1",
}


def _base(hint: Any) -> tuple[type, bool]:
    """The scalar type of a field's annotation and whether it may be None."""
    args = typing.get_args(hint)
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        rest = [a for a in args if a is not type(None)]
        if len(rest) != 1:
            raise TypeError(f"unsupported configuration type {hint!r}")
        return _base(rest[0])[0], True
    if typing.get_origin(hint) is typing.Literal:
        return str, False
    if typing.get_origin(hint) is tuple:
        if args != (str, Ellipsis):
            raise TypeError(f"unsupported configuration type {hint!r} (tuples are tuple[str, ...])")
        return tuple, False
    return hint, False


@dataclass(frozen=True, kw_only=True)
class Config:
    """Base of every typed configuration: validation on construction, mapping round trips."""

    def __post_init__(self) -> None:
        for name, (kind, optional, meta) in self.fields().items():
            value = getattr(self, name)
            if value is None:
                if not optional:
                    raise ConfigError(f"{name} needs a value")
                continue
            value = _coerce(name, value, kind)
            object.__setattr__(self, name, value)
            _bounded(name, value, meta)
        self.validate()

    def validate(self) -> None:
        """Checks across fields (overridden); raise `ConfigError` naming the fields."""

    @classmethod
    def fields(cls) -> dict[str, tuple[type, bool, Option]]:
        """Each field's scalar type, whether it may be None, and its `Option`."""
        hints = typing.get_type_hints(cls)
        out: dict[str, tuple[type, bool, Option]] = {}
        for f in dataclasses.fields(cls):
            kind, optional = _base(hints[f.name])
            meta = f.metadata.get("option") or Option(f.name)
            out[f.name] = (kind, optional, meta)
        return out

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], *, where: str = "") -> Self:
        """The configuration of ``data``: every key a field, every value of its type."""
        if not isinstance(data, Mapping):
            raise ConfigError(f"{where or cls.__name__} must be a table of fields")
        known = cls.fields()
        for key in data:
            if key not in known:
                prefix = f"{where}: " if where else ""
                raise ConfigError(f"{prefix}unknown field {key!r} (fields: {', '.join(known)})")
        try:
            return cls(**dict(data))
        except ConfigError as err:
            raise ConfigError(f"{where}: {err}" if where else str(err)) from None

    def to_mapping(self) -> dict[str, Any]:
        """The fields that are set (not None), as plain values (paths as text)."""
        out: dict[str, Any] = {}
        for name in self.fields():
            value = getattr(self, name)
            if isinstance(value, tuple):
                out[name] = list(value)
            elif value is not None:
                out[name] = str(value) if isinstance(value, Path | Fraction) else value
        return out


def options_of(cls: type[Config]) -> dict[str, tuple[type, bool, Any, Option]]:
    """Each field of ``cls``: scalar type, optional, default and `Option` (for adapters)."""
    defaults = {f.name: f.default for f in dataclasses.fields(cls)}
    return {n: (k, o, defaults[n], m) for n, (k, o, m) in cls.fields().items()}


def _coerce(name: str, value: Any, kind: type) -> Any:
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if kind is Path and isinstance(value, str):
        value = Path(value)
    if kind is Fraction:
        value = _fraction(name, value)
    if kind is tuple:
        if not (isinstance(value, list | tuple) and all(isinstance(v, str) for v in value)):
            raise ConfigError(f"{name} needs {_SCALARS[tuple]}, got {value!r}")
        value = tuple(value)
    if (kind is int and isinstance(value, bool)) or not isinstance(value, kind):
        wanted = _SCALARS.get(kind, "text" if kind is str else kind.__name__)
        raise ConfigError(f"{name} needs {wanted}, got {value!r}")
    if isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(f"{name} must be finite, got {value!r}")
    return value


def _fraction(name: str, value: Any) -> Any:
    """``value`` as an exact `Fraction`: text such as ``"1/10"`` or ``"0.1"``, an integer, or a
    float read as the decimal it prints as (``0.1`` is 1/10)."""
    if isinstance(value, bool) or not isinstance(value, str | int | float | Fraction):
        return value  # refused by the type check, naming the field
    try:
        return Fraction(repr(value) if isinstance(value, float) else value)
    except (ValueError, ZeroDivisionError, OverflowError):
        shown = value[:40] if isinstance(value, str) else value
        raise ConfigError(f"{name} needs {_SCALARS[Fraction]}, got {shown!r}") from None


def _bounded(name: str, value: Any, meta: Option) -> None:
    if meta.choices and value not in meta.choices:
        raise ConfigError(f"{name} takes {', '.join(meta.choices)}, got {value!r}")
    if isinstance(value, bool) or not isinstance(value, int | float):
        return
    if meta.low is not None and value < meta.low:
        raise ConfigError(f"{name} must be at least {meta.low:g}, got {value:,}")
    if meta.high is not None and value > meta.high:
        why = f" ({meta.why})" if meta.why else ""
        raise ConfigError(f"{name} must be at most {meta.high:g}{why}, got {value:,}")


MAX_FILE_BYTES = 1 << 20
"""The largest configuration file read (a run's is a few hundred bytes)."""


def load_mapping(path: Path) -> dict[str, Any]:
    """A TOML or JSON file (by its suffix; TOML otherwise) as a mapping, or `ConfigError`."""
    try:
        if not path.is_file():  # a fifo or /dev/zero would be read for ever
            what = "does not exist" if not path.exists() else "is not a regular file"
            raise ConfigError(f"cannot read {path}: it {what}")
        with path.open("rb") as stream:
            raw = stream.read(MAX_FILE_BYTES + 1)
        if len(raw) > MAX_FILE_BYTES:
            raise ConfigError(
                f"{path} is larger than {MAX_FILE_BYTES // 1024:,} KiB: a configuration is a "
                "few lines"
            )
        text = raw.decode("utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise ConfigError(f"cannot read {path}: {getattr(err, 'strerror', None) or err}") from None
    try:
        data = json.loads(text) if path.suffix == ".json" else tomllib.loads(text)
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as err:
        kind = "JSON" if path.suffix == ".json" else "TOML"
        raise ConfigError(f"{path} is not valid {kind}: {err}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path} must hold a table of fields")
    return data


def dump_toml(data: Mapping[str, Any]) -> str:
    """``data`` (scalars at the top, then tables of scalars) as TOML text."""
    lines: list[str] = []
    tables: list[tuple[str, Mapping[str, Any]]] = []
    for key, value in data.items():
        if isinstance(value, Mapping):
            tables.append((key, value))
        else:
            lines.append(f"{key} = {_toml_value(value)}")
    for name, table in tables:
        lines += ["", f"[{name}]"] + [f"{k} = {_toml_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return json.dumps(str(value))
