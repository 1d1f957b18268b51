"""The command line of a study (``analyze STUDY``, ``export STUDY``): flags from its configuration.

`add_study` declares one flag per field of the study's configuration and of the command's
output options (`protocol.commands.options.add_options`: no default is restated here), plus
``--config FILE`` and ``--save-config FILE``. `study_config` reads them back: the typed flags
over the file's fields over the defaults, validated by the configuration itself, so the
command refuses what the library refuses, worded with the flag (a bad value read from the
file is named with the file and its field). A field that has no default must be given, by a
flag or the file; without either it is refused as argparse refuses a required flag.
`protocol.commands.options.save_config` writes the study's record
(`specs.study_config.Catalogue.record`) once it ran.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from protocol.commands.guard import OptionError
from protocol.commands.options import add_config_files, add_options, flag_error, flag_of
from protocol.config import Config, ConfigError, load_mapping, options_of
from specs.study_config import Catalogue, Limits

__all__ = ["add_study", "required_fields", "study_config"]


def add_study(parser: argparse.ArgumentParser, cls: type[Config], *outputs: type[Config]) -> None:
    """The flags of ``cls`` (its own fields, then the `Limits` it shares) and of each of
    ``outputs``, then ``--config`` and ``--save-config``."""
    shared = set(Limits.fields())
    add_options(parser, cls, skip=shared)
    add_options(parser, cls, skip=set(cls.fields()) - shared)
    for output in outputs:
        add_options(parser, output)
    add_config_files(parser, "this study's configuration", metavar="FILE.toml")
    parser.set_defaults(study_prog=parser.prog)


def required_fields(cls: type[Config]) -> list[str]:
    """The fields of ``cls`` that have no default (declared non-optional, default None)."""
    return [
        n
        for n, (_, optional, default, _) in options_of(cls).items()
        if default is None and not optional
    ]


def study_config(catalogue: Catalogue, name: str, args: argparse.Namespace) -> Config:
    """The configuration of study ``name`` on the command line: the flags typed over the
    ``--config`` file's fields over the defaults, validated."""
    cls = catalogue.configs[name]
    path: Path | None = getattr(args, "config", None)
    where = f"--config {path}"
    base: dict[str, Any] = {}
    if path is not None:
        if path.exists() and not path.is_file():
            raise ConfigError(f"{where}: is not a file")
        base = catalogue.fields(load_mapping(path), name=name, where=where)
    given = getattr(args, "given_flags", None) if path is not None else None
    values = dict(base)
    for field in options_of(cls):
        if given is None or field in given or field not in values:
            values[field] = getattr(args, field)
    _require(cls, values, getattr(args, "study_prog", f"rolltrack {name}"))
    try:
        return cls(**values)
    except ConfigError as err:
        named = next((f for f in options_of(cls) if str(err).startswith(f + " ")), None)
        if named in base and (given is None or named not in given):
            raise ConfigError(f"{where}: {err}") from None
        raise flag_error(cls, err) from None


def _require(cls: type[Config], values: dict[str, Any], prog: str) -> None:
    """Refuse the fields without a default left out, as argparse refuses required flags."""
    options = options_of(cls)
    missing = []
    for field in required_fields(cls):
        if values.get(field) is None:
            meta = options[field][3]
            missing.append("/".join([flag_of(field, meta), *([meta.short] if meta.short else [])]))
    if missing:
        raise OptionError(f"{prog}: the following arguments are required: {', '.join(missing)}")
