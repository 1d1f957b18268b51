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
import re
import sys
from collections.abc import Collection, Mapping
from fractions import Fraction
from pathlib import Path
from typing import Any, TypeVar

from protocol.commands.guard import OptionError
from protocol.config import Config, ConfigError, Option, dump_toml, options_of

__all__ = [
    "add_config_files",
    "add_options",
    "config_from",
    "flag_error",
    "flag_of",
    "flagged",
    "save_config",
]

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
        if kind is tuple:  # repeatable; None when not typed (the field's default then)
            parser.add_argument(
                *flags, dest=name, action="append", default=None, help=meta.help, **extra
            )
            continue
        parser.add_argument(
            *flags,
            dest=name,
            type=Path if kind is Path else str if kind is Fraction else kind,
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
    for name, (kind, _, _, _) in options_of(cls).items():
        typed = getattr(args, name, None)
        if kind is tuple and typed is None:
            continue  # a repeatable flag not typed: the file's values or the default
        if hasattr(args, name) and (given is None or name in given or name not in values):
            values[name] = typed
    try:
        return cls(**values)
    except ConfigError as err:
        raise flag_error(cls, err) from None


def flag_error(cls: type[Config], err: Exception) -> OptionError:
    """``err`` said with flags (for the command line): a leading field name, and every field
    name in backquotes (how the library names a field inside a sentence: ```safety_only```),
    replaced by its flag."""
    return OptionError(flagged(cls, str(err)))


def flagged(cls: type[Config], text: str) -> str:
    """``text`` with the field names of ``cls`` (leading, or in backquotes) as their flags."""
    flags = {n: flag_of(n, meta) for n, (_, _, _, meta) in options_of(cls).items() if meta.cli}
    for name, flag in flags.items():
        if text.startswith(name + " "):
            text = flag + text[len(name) :]
            break
    return re.sub(r"`(\w+)`", lambda m: flags.get(m[1], m[0]), text)


def add_config_files(parser: argparse.ArgumentParser, what: str, metavar: str = "RUN.toml") -> None:
    """``--config FILE`` (read ``what`` from a TOML or JSON file, flags typed beside it
    winning) and ``--save-config FILE`` (write it once the command has run: `save_config`);
    both absent from the namespace when not given."""
    parser.add_argument(
        "--config",
        type=Path,
        metavar=metavar,
        default=argparse.SUPPRESS,
        help=f"read {what} from a TOML or JSON file (typed flags win)",
    )
    parser.add_argument(
        "--save-config",
        type=Path,
        metavar=metavar,
        default=argparse.SUPPRESS,
        help=f"write {what} to a file (once it has run)",
    )


def save_config(path: Path | None, record: Mapping[str, Any]) -> None:
    """Write ``record`` as TOML to ``--save-config`` ``path`` (nothing when None); a file that
    cannot be written is one line naming the flag."""
    if path is None:
        return
    try:
        path.write_text(dump_toml(record), encoding="utf-8")
    except OSError as err:
        raise OptionError(f"--save-config {path}: {err.strerror or err}") from None
    print(f"configuration written to {path}", file=sys.stderr)
