"""The command line of a typed configuration: flags generated from a `protocol.config.Config`.

`add_options` declares one flag per field, with the field's own default, help, choices and
spelling; `config_from` reads the parsed arguments back into the configuration (over values
from a file, for ``--config``: what was typed wins). A `ConfigError` that names a field is
re-worded with its flag (`flag_error`), so the command line says ``--period`` where the
library says ``period``. No default is repeated here: the dataclass holds them.

Examples
--------
>>> import argparse
>>> from dataclasses import dataclass
>>> from protocol.config import Config, option
>>> @dataclass(frozen=True, kw_only=True)
... class Toy(Config):
...     size: int = option(3, "ring size", low=1, short="-n")
...     fast: bool = option(False, "go fast")
>>> p = argparse.ArgumentParser()
>>> add_options(p, Toy)
>>> config_from(Toy, p.parse_args(["-n", "5"]))
Toy(size=5, fast=False)
>>> config_from(Toy, p.parse_args(["--fast"]), base={"size": 2}, given={"fast"})
Toy(size=2, fast=True)
"""

from __future__ import annotations

import argparse
from collections.abc import Collection, Mapping
from pathlib import Path
from typing import Any, TypeVar

from protocol.commands.guard import OptionError
from protocol.config import Config, ConfigError, Option, options_of

__all__ = ["add_options", "config_from", "flag_error", "flag_of"]

C = TypeVar("C", bound=Config)


def flag_of(name: str, meta: Option) -> str:
    """The long flag of field ``name``."""
    return meta.flag or "--" + name.replace("_", "-")


def add_options(
    parser: argparse.ArgumentParser,
    cls: type[Config],
    *,
    skip: Collection[str] = (),
    choices: Mapping[str, tuple[str, ...]] | None = None,
) -> None:
    """One flag per field of ``cls`` (except ``skip`` and fields marked ``cli=False``);
    ``choices`` adds choices known only at run time (a model's variants)."""
    for name, (kind, _, default, meta) in options_of(cls).items():
        if name in skip or not meta.cli:
            continue
        flags = [flag_of(name, meta)] + ([meta.short] if meta.short else [])
        extra: dict[str, Any] = {}
        picks = (choices or {}).get(name) or meta.choices
        if picks:
            extra["choices"] = picks
        if kind is bool:
            parser.add_argument(
                *flags, dest=name, action="store_true", default=default, help=meta.help
            )
            continue
        if meta.metavar and not picks:
            extra["metavar"] = meta.metavar
        parser.add_argument(
            *flags,
            dest=name,
            type=Path if kind is Path else kind,
            default=default,
            help=meta.help,
            **extra,
        )


def config_from(
    cls: type[C],
    args: argparse.Namespace,
    *,
    base: Mapping[str, Any] | None = None,
    given: Collection[str] | None = None,
) -> C:
    """The configuration of the parsed ``args``: the fields in ``given`` (typed on the command
    line; all, if None) over ``base`` (read from a file), over the defaults."""
    values = dict(base or {})
    for name in options_of(cls):
        if hasattr(args, name) and (given is None or name in given or name not in values):
            values[name] = getattr(args, name)
    try:
        return cls(**values)
    except ConfigError as err:
        raise flag_error(cls, err) from None


def flag_error(cls: type[Config], err: ConfigError) -> OptionError:
    """``err`` with a leading field name replaced by its flag (for the command line)."""
    text = str(err)
    for name, (_, _, _, meta) in options_of(cls).items():
        if text.startswith(name + " ") and meta.cli:
            return OptionError(flag_of(name, meta) + text[len(name) :])
    return OptionError(text)
