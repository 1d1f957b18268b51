"""What every ``rolltrack sim SCENARIO`` shares: flags from its configuration, run files, output.

A scenario's flags are generated from its typed configuration (`sim.scenarios.configs`, by
`protocol.commands.options.add_options`), so no default is repeated here. The few flags a
dataclass field cannot generate are declared by hand and take their help, choices and default
from the field: the fault (a positional, `add_fault`), ``on|off`` switches (`add_on_off`),
``--program FIELD=VALUE`` (`add_program`) and ``--paper-switch`` (`sim.commands.turn`);
``tests/sim/test_scenario_configs.py`` checks that every field has its flag or is set only from
a file or from Python.

``--config run.toml`` reads a run (``scenario = "recover"`` and the configuration's fields,
TOML or JSON; `load_run`) under the flags typed beside it, which win; ``--save-config
run.toml`` writes the run's once it has run (`save_run`); every ``--format json`` result
records the configuration under ``config`` (`report`), as the ``--summary`` JSON does.
"""

from __future__ import annotations

import argparse
import json
import os
from collections.abc import Collection
from pathlib import Path
from typing import Any, TypeVar

from protocol.commands.guard import check_outputs
from protocol.commands.options import config_from, save_config
from protocol.config import load_mapping, options_of
from sim.scenarios.configs import Outputs, SimConfig

__all__ = [
    "SCENARIO_KEY",
    "ProgramCommandError",
    "SimError",
    "add_fault",
    "add_on_off",
    "add_outputs",
    "add_program",
    "check_display",
    "check_files",
    "load_run",
    "outputs_of",
    "report",
    "save_run",
]

C = TypeVar("C", bound=SimConfig)

SCENARIO_KEY = "scenario"
"""The key of a run file that names its scenario (beside the configuration's fields)."""


class SimError(ValueError):
    """A bad simulation option (module count, duration, output file...)."""


class ProgramCommandError(SimError):
    """A bad option for a program scenario (reported in one line, exit 2)."""


# -- flags ------------------------------------------------------------------------------------
def add_outputs(p: argparse.ArgumentParser, *, plot: bool = True, gui: bool = True) -> None:
    """The files a program scenario writes, ``--gui`` and ``--format``."""
    p.add_argument("--record", type=Path, metavar="FILE", help="write a .gif or .mp4")
    if plot:
        p.add_argument("--plot", type=Path, metavar="FILE", help="write the timeline (.png)")
    p.add_argument("--csv", type=Path, metavar="FILE", help="write the trajectory as CSV")
    p.add_argument("--summary", type=Path, metavar="FILE", help="write the JSON summary")
    if gui:
        p.add_argument(
            "--gui", action="store_true", help="open pybullet's window (needs a display)"
        )
    p.add_argument("--format", choices=("text", "json"), default="text")


def add_program(p: argparse.ArgumentParser) -> None:
    """``--program FIELD=VALUE`` (repeatable): the ``program`` field, a table of fields."""
    p.add_argument(
        "--program",
        action="append",
        dest="program_items",
        default=[],
        metavar="FIELD=VALUE",
        help="set a field of the module program's ControllerConfig (an integer, or "
        "true/false), e.g. timeout=20; a value that breaks a derived bound is refused "
        "(repeatable)",
    )


def _field(cls: type[SimConfig], name: str) -> tuple[Any, Any]:
    _, _, default, meta = options_of(cls)[name]
    return default, meta


def add_fault(p: argparse.ArgumentParser, cls: type[SimConfig]) -> None:
    """The ``fault`` field as a positional (which a ``--config`` file may give instead)."""
    _, meta = _field(cls, "fault")
    p.add_argument(  # its choices checked by the configuration (argparse checks a default)
        "fault",
        nargs="?",
        default=argparse.SUPPRESS,
        metavar="{" + ",".join(meta.choices) + "}",
        help=meta.help,
    )


def _on_off(value: str) -> bool:
    if value not in ("on", "off"):
        raise argparse.ArgumentTypeError(f"expected on or off, got {value!r}")
    return value == "on"


def add_on_off(p: argparse.ArgumentParser, cls: type[SimConfig], name: str) -> None:
    """A bool field as ``--name on|off`` (its default said in the help)."""
    default, meta = _field(cls, name)
    p.add_argument(
        "--" + name.replace("_", "-"),
        dest=name,
        type=_on_off,
        default=argparse.SUPPRESS,
        metavar="on|off",
        help=f"{meta.help} (default {'on' if default else 'off'})",
    )


# -- the run ----------------------------------------------------------------------------------
def load_run(cls: type[C], args: argparse.Namespace, *, positional: Collection[str] = ()) -> C:
    """The configuration of the command line: a ``--config`` file (checked alone first) under
    the flags typed, which win (``positional``: fields a typed positional sets)."""
    path: Path | None = getattr(args, "config", None)
    data: dict[str, Any] = {} if path is None else load_mapping(path)
    name = data.pop(SCENARIO_KEY, None)
    if name is not None and name != args.scenario:
        raise SimError(f"--config {path} is a run of {name!r}, not of {args.scenario!r}")
    if path is not None:
        cls.from_mapping(data, where=f"--config {path}")
    typed = _program_fields(getattr(args, "program_items", None) or [])
    if typed:
        data["program"] = {**(data.get("program") or {}), **typed}
    given: set[str] | None = None
    if path is not None:
        given = set(getattr(args, "given_flags", ()))
        given |= {n for n in positional if hasattr(args, n)}
    return config_from(cls, args, base=data, given=given)


def _program_fields(items: list[str]) -> dict[str, int | bool]:
    """``FIELD=VALUE`` options as ControllerConfig fields (checked by the config itself)."""
    fields: dict[str, int | bool] = {}
    for item in items:
        name, sep, raw = item.partition("=")
        if not sep or not name.isidentifier():
            raise ProgramCommandError(f"--program takes FIELD=VALUE, got {item!r}")
        if raw.lower() in ("true", "false"):
            fields[name] = raw.lower() == "true"
        else:
            try:
                fields[name] = int(raw)
            except ValueError:
                raise ProgramCommandError(
                    f"--program {name}: an integer or true/false, got {raw!r}"
                ) from None
    return fields


def outputs_of(args: argparse.Namespace) -> Outputs:
    """The outputs of a program scenario; ``--csv`` without ``--summary`` writes the summary
    beside it."""
    csv: Path | None = args.csv
    summary = args.summary or (None if csv is None else csv.with_suffix(".json"))
    return Outputs(record=args.record, csv=csv, plot=getattr(args, "plot", None), summary=summary)


def check_display(args: argparse.Namespace) -> None:
    """``--gui`` without a display is refused before pybullet says anything."""
    from sim.display import display_available

    if getattr(args, "gui", False) and not display_available():
        shown = os.environ.get("DISPLAY") or "not set"
        raise SimError(f"--gui needs a display and no X server answers (DISPLAY {shown})")


def check_files(args: argparse.Namespace, outputs: Any) -> None:
    """``--save-config`` writable, and not a file another output writes (before the run)."""
    saved: Path | None = getattr(args, "save_config", None)
    if saved is None:
        return
    named = [
        ("--save-config", saved),
        ("--record", getattr(outputs, "record", None)),
        ("--csv", getattr(outputs, "csv", None)),
        ("--summary", getattr(outputs, "summary", None)),
        ("--plot", getattr(outputs, "plot", None)),
    ]
    check_outputs(named)


def save_run(args: argparse.Namespace, config: SimConfig) -> None:
    """Write the run's configuration to ``--save-config`` (once the run has run: a refused
    run writes nothing)."""
    record = {SCENARIO_KEY: args.scenario, **config.to_mapping()}
    save_config(getattr(args, "save_config", None), record)


def report(result: Any, fmt: str, config: SimConfig) -> None:
    """Print ``result``: a table, or JSON that records ``config`` under ``config``."""
    if fmt == "json":
        data = result.to_json() | {"config": config.to_mapping()}
        print(json.dumps(data, indent=2, default=str))
    else:
        print(result.render())
