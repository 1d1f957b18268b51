"""``rolltrack sim recover | complete | faults``: the module program on a simulated loop.

``sim snake`` (`sim.commands.snake`) is registered here too and reuses these options.

Mounted by `sim.commands.sim` (one call, `register_program_scenarios`); pybullet is imported
only when a subcommand runs. Bad input -- an odd size, a table with no plan for that size, an
unsafe program configuration (`protocol.controller.ControllerError`, naming the field) -- is
one line and exit code 2; a run that does not end as it should (no recovery within the bound,
a fault not handled as the checker says) exits 1.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path
from typing import Any

__all__ = ["ProgramCommandError", "register_program_scenarios"]

SIDES = ("left", "right")
MAX_MODULES = 16
"""The largest loop `kinematics.planner` plans for (sizes without a committed plan are planned
on the fly, which takes seconds to minutes)."""
TABLE_CHOICES = ("printed", "repaired", "planned")
FAULT_CHOICES = ("break", "restart", "restart-leader", "loss-recovery", "loss")
DEFAULT_LOSS, DEFAULT_BREAK_FORCE = 0.05, 600.0
"""`sim.scenarios.faults.LOSS` and ``BREAK_FORCE``, here so that bad input is refused before
pybullet is imported (a test holds them equal)."""


class ProgramCommandError(ValueError):
    """A bad option for a program scenario (reported in one line, exit 2)."""


def _outputs(p: argparse.ArgumentParser) -> None:
    p.add_argument("--record", type=Path, metavar="FILE", help="write a .gif or .mp4")
    p.add_argument("--plot", type=Path, metavar="FILE", help="write the timeline (.png)")
    p.add_argument("--csv", type=Path, metavar="FILE", help="write the trajectory as CSV")
    p.add_argument("--summary", type=Path, metavar="FILE", help="write the JSON summary")
    p.add_argument("--gui", action="store_true", help="open pybullet's window (needs a display)")
    p.add_argument("--format", choices=("text", "json"), default="text")


def _loop(p: argparse.ArgumentParser) -> None:
    p.add_argument("--modules", "-n", type=int, default=6, metavar="N", help="even, >= 6")
    p.add_argument("--seed", type=int, default=0, metavar="K", help="the program's coin flips")
    p.add_argument(
        "--table",
        choices=TABLE_CHOICES,
        default=None,
        help="recovery plan: Table 3 printed or repaired (6 modules), or planned "
        "(default: repaired for 6, planned otherwise)",
    )
    p.add_argument(
        "--torque",
        type=float,
        default=None,
        metavar="NM",
        help="joint torque (default: 6 N m, or what the plan needs)",
    )
    p.add_argument(
        "--program",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="set a field of the module program's ControllerConfig (an integer, or true/false), "
        "e.g. timeout=20; a value that breaks a derived bound is refused (repeatable)",
    )


def register_program_scenarios(
    scenarios: argparse._SubParsersAction[argparse.ArgumentParser],
) -> None:
    """Add ``recover``, ``complete`` and ``faults`` to the ``sim`` subcommands."""
    recover = scenarios.add_parser(
        "recover",
        help="a loop lying flat stands itself up by the verified module program",
        description="The loop starts flat on the floor; every module runs the verified program "
        "(loop detection, ring size, election, hop-counted recovery, modes); it stands up and "
        "rolls away. Exit 0 if it stood and rolled a module length within the stated bound.",
    )
    _loop(recover)
    recover.add_argument("--side", choices=SIDES, default="left", help="the faces it lies on")
    recover.add_argument(
        "--leader",
        type=int,
        default=None,
        metavar="I",
        help="make module I the leader through the checker's oracle (default: elected)",
    )
    recover.add_argument(
        "--one-table",
        action="store_true",
        help="run the LEFT table from both sides (the paper prints one table)",
    )
    recover.add_argument(
        "--seconds", type=float, default=None, metavar="S", help="time bound (default: stated)"
    )
    _outputs(recover)
    recover.set_defaults(handler=_recover)

    complete = scenarios.add_parser(
        "complete",
        help="roll, knocked flat, stand up, roll, TURN, ROLL: one run, one video",
        description="One run without reloading: the loop rolls, a push knocks it flat, the "
        "program stands it up, it rolls, gets TURN (turns: gamma 5, sim.turning) and ROLL.",
    )
    _loop(complete)
    _outputs(complete)
    complete.set_defaults(handler=_complete)

    faults = scenarios.add_parser(
        "faults",
        help="a recovery with a fault: a connector breaks, a module restarts, messages are lost",
        description="A recovery with one fault; prints what the program did beside what the "
        "checker says it does. Exit 1 if they differ.",
    )
    faults.add_argument("fault", choices=FAULT_CHOICES, help="the fault to inject")
    _loop(faults)
    faults.add_argument(
        "--loss", type=float, default=None, metavar="P", help="loss probability (default 0.05)"
    )
    faults.add_argument(
        "--break-force",
        type=float,
        default=None,
        metavar="N",
        help="connector break load (default 600 N)",
    )
    _outputs(faults)
    faults.set_defaults(handler=_faults)


def _check_display(args: argparse.Namespace) -> None:
    from sim.display import display_available

    if args.gui and not display_available():
        shown = os.environ.get("DISPLAY") or "not set"
        raise ProgramCommandError(
            f"--gui needs a display and no X server answers (DISPLAY {shown})"
        )


def _common(args: argparse.Namespace) -> dict[str, Any]:
    """The options every program scenario takes, checked before pybullet is imported."""
    n = args.modules
    if n < 6 or n % 2:
        raise ProgramCommandError(f"--modules must be even and at least 6, got {n}")
    if n > MAX_MODULES:
        raise ProgramCommandError(f"--modules {n} is more than the planner plans ({MAX_MODULES})")
    if args.table in ("printed", "repaired") and n != 6:
        raise ProgramCommandError(f"Table 3 is for 6 modules; --table {args.table} needs -n 6")
    leader = getattr(args, "leader", None)
    if leader is not None and not 0 <= leader < n:
        raise ProgramCommandError(f"--leader must be a module 0..{n - 1}, got {leader}")
    if args.torque is not None and not 0 < args.torque < math.inf:
        raise ProgramCommandError(f"--torque must be positive and finite, got {args.torque}")
    return {
        "program": _program_fields(args.program),
        "modules": args.modules,
        "seed": args.seed,
        "table": args.table,
        "torque": args.torque,
        "gui": args.gui,
        "record": args.record,
        "plot": args.plot,
        "csv": args.csv,
        "summary": args.summary or (None if args.csv is None else args.csv.with_suffix(".json")),
    }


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


def _print(result: Any, fmt: str) -> None:
    if fmt == "json":
        print(json.dumps(result.to_json(), indent=2, default=str))
    else:
        print(result.render())


def _recover(args: argparse.Namespace) -> int:
    _check_display(args)
    common = _common(args)
    from sim.scenarios.config import ScenarioError
    from sim.scenarios.recover import run

    options = common | {
        "side": args.side,
        "leader": args.leader,
        "one_table": args.one_table,
        "seconds": args.seconds,
    }
    if args.seconds is not None and not args.seconds > 0:
        raise ProgramCommandError(f"--seconds must be positive, got {args.seconds}")
    try:
        result = run(**options)
    except ScenarioError as err:
        raise ProgramCommandError(str(err)) from None
    _print(result, args.format)
    if not result.success:
        print("rolltrack: the loop did not stand up and roll within the bound", file=sys.stderr)
        return 1
    return 0


def _complete(args: argparse.Namespace) -> int:
    _check_display(args)
    common = _common(args)
    from sim.scenarios.complete import run
    from sim.scenarios.config import ScenarioError

    try:
        result = run(**common)
    except ScenarioError as err:
        raise ProgramCommandError(str(err)) from None
    _print(result, args.format)
    if not result.success:
        print(f"rolltrack: the run stopped in phase {result.failed_phase}", file=sys.stderr)
        return 1
    return 0


def _faults(args: argparse.Namespace) -> int:
    _check_display(args)
    common = _common(args)
    loss = DEFAULT_LOSS if args.loss is None else args.loss
    force = DEFAULT_BREAK_FORCE if args.break_force is None else args.break_force
    if not 0.0 <= loss <= 1.0:
        raise ProgramCommandError(f"--loss must be a probability in [0, 1], got {loss}")
    if not 0 < force < math.inf:
        raise ProgramCommandError(f"--break-force must be positive and finite, got {force}")
    from sim.scenarios.config import ScenarioError
    from sim.scenarios.faults import run

    try:
        result = run(args.fault, loss=loss, break_force=force, **common)
    except ScenarioError as err:
        raise ProgramCommandError(str(err)) from None
    _print(result, args.format)
    if not result.as_claimed:
        print("rolltrack: the program did not do what the checker says", file=sys.stderr)
        return 1
    return 0
