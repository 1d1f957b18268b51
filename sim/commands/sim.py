"""``rolltrack sim roll``: run the rolling scenario in pybullet and report what it measured.

pybullet is imported only when the subcommand runs, so ``rolltrack topologies`` never loads it.
For the same reason the flags of ``sim roll`` declare no defaults: an option not typed is left
out of the `sim.scenarios.roll.RollConfig` the command builds (`roll_options`), which takes
its own defaults, defined once there.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from sim.commands.program import ProgramCommandError, register_program_scenarios
from sim.commands.snake import register_snake
from sim.commands.turn import register_turn

if TYPE_CHECKING:
    from sim.scenarios.roll import RollConfig, RollOutputs

__all__ = ["INPUT_ERRORS", "ROLL_FLAGS", "SimError", "register", "roll_options"]


class SimError(ValueError):
    """A bad simulation option (module count, duration, output file...)."""


INPUT_ERRORS: tuple[type[Exception], ...] = (SimError, ProgramCommandError)

ROLL_FLAGS: dict[str, str] = {
    "modules": "modules",
    "seconds": "seconds",
    "seed": "seed",
    "theta": "theta",
    "noise": "noise_std",
    "gait": "gait",
    "push": "push",
}
"""Each ``sim roll`` option of the run (its argparse ``dest``) and the `RollConfig` field it
sets; each defaults to ``None``, not given."""


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("sim", help="run a pybullet scenario of a SuperBot rolling track")
    scenarios = p.add_subparsers(dest="scenario", metavar="SCENARIO", parser_class=type(p))
    scenarios.required = True
    roll = scenarios.add_parser(
        "roll",
        help="a closed loop rolls by the paper's reactive gait (Eqs 1-3)",
        description="A closed loop of N SuperBot modules rolls by the reactive gait, each module "
        "reading only its own accelerometer; prints distance, speed, drift and real-time factor.",
    )
    roll.add_argument("--modules", "-n", type=int, metavar="N", help="even, >= 6")
    roll.add_argument("--seconds", type=float, metavar="S", help="simulated time")
    roll.add_argument("--seed", type=int, metavar="K", help="noise and sampling seed")
    roll.add_argument(
        "--theta",
        type=float,
        metavar="DEG",
        help="tip angle θ of Eqs 2-3 (default: 30 below the regular polygon's)",
    )
    roll.add_argument("--noise", type=float, metavar="SD", help="accelerometer noise, m/s^2")
    roll.add_argument(
        "--gait",
        metavar="NAME",
        help="reading of the index rule: corner (default), left-on-side (literal), "
        "leading-on-side, nearest",
    )
    roll.add_argument("--push", type=float, metavar="NS", help="sideways impulse at 1 s, N s")
    roll.add_argument("--record", type=Path, metavar="FILE", help="write a .gif or .mp4")
    roll.add_argument(
        "--csv",
        type=Path,
        metavar="FILE",
        help="write the trajectory as CSV (joints, modes, messages; see sim.trajectory), "
        "its messages beside it and a JSON summary (FILE with .json, unless --summary)",
    )
    roll.add_argument("--summary", type=Path, metavar="FILE", help="write the JSON summary")
    roll.add_argument(
        "--plot", type=Path, metavar="FILE", help="write a timeline (.png): modes, height, speed"
    )
    roll.add_argument(
        "--gui",
        action="store_true",
        help="open pybullet's window, the camera following the loop (needs a display)",
    )
    roll.add_argument("--format", choices=("text", "json"), default="text")
    roll.set_defaults(handler=_roll)
    register_program_scenarios(scenarios)  # recover, complete, faults (sim.commands.program)
    register_turn(scenarios)  # turn (sim.commands.turn)
    register_snake(scenarios)  # snake (sim.commands.snake, reusing program's options)


def _roll(args: argparse.Namespace) -> int:
    from sim.display import display_available

    if args.gui and not display_available():  # before pybullet says anything
        shown = os.environ.get("DISPLAY") or "not set"
        raise SimError(f"--gui needs a display and no X server answers (DISPLAY {shown})")
    from sim.scenarios.roll import ScenarioError, run

    try:
        config, outputs = roll_options(args)
        result = run(config, outputs, gui=args.gui)
    except ScenarioError as err:
        raise SimError(str(err)) from None
    if args.format == "json":
        print(json.dumps(result.to_json(), indent=2))
    else:
        print(result.render())
    if not result.upright:
        print("rolltrack: the loop fell over", file=sys.stderr)
        return 1
    return 0


def roll_options(args: argparse.Namespace) -> tuple[RollConfig, RollOutputs]:
    """The run and the outputs ``sim roll`` asks for: the options given, every other field
    its `RollConfig` default; ``--csv`` without ``--summary`` writes the summary beside it."""
    from sim.scenarios.roll import RollConfig, RollOutputs

    given: dict[str, Any] = {
        field: getattr(args, dest)
        for dest, field in ROLL_FLAGS.items()
        if getattr(args, dest) is not None
    }
    config = RollConfig(**given)
    summary = args.summary or (None if args.csv is None else args.csv.with_suffix(".json"))
    return config, RollOutputs(record=args.record, csv=args.csv, plot=args.plot, summary=summary)
