"""``rolltrack sim roll``: run the rolling scenario in pybullet and report what it measured.

The flags of ``sim roll`` are generated from `sim.scenarios.configs.RollConfig` (defaults
defined once there; `roll_options`), and so are those of every other scenario
(`sim.commands.program`, `sim.commands.snake`, `sim.commands.turn`). pybullet is imported only
when the subcommand runs, so ``rolltrack topologies`` never loads it.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from protocol.commands.options import add_config_files, add_options
from protocol.config import ConfigError
from sim.commands.program import register_program_scenarios
from sim.commands.scenario import (
    ProgramCommandError,
    SimError,
    check_display,
    check_files,
    load_run,
    report,
    save_run,
)
from sim.commands.snake import register_snake
from sim.commands.turn import register_turn
from sim.scenarios.configs import RollConfig

if TYPE_CHECKING:
    from sim.scenarios.roll import RollOutputs

__all__ = ["INPUT_ERRORS", "SimError", "register", "roll_options"]

INPUT_ERRORS: tuple[type[Exception], ...] = (SimError, ProgramCommandError, ConfigError)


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
    add_options(roll, RollConfig)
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
    add_config_files(roll, "the run")
    roll.set_defaults(handler=_roll)
    register_program_scenarios(scenarios)  # recover, complete, faults (sim.commands.program)
    register_turn(scenarios)  # turn (sim.commands.turn)
    register_snake(scenarios)  # snake (sim.commands.snake, reusing program's options)


def _roll(args: argparse.Namespace) -> int:
    check_display(args)  # before pybullet says anything
    config, outputs = roll_options(args)
    check_files(args, outputs)
    from sim.scenarios.roll import run

    result = run(config, outputs, gui=args.gui)
    save_run(args, config)
    report(result, args.format, config)
    if not result.upright:
        print("rolltrack: the loop fell over", file=sys.stderr)
        return 1
    return 0


def roll_options(args: argparse.Namespace) -> tuple[RollConfig, RollOutputs]:
    """The run and the outputs ``sim roll`` asks for (a ``--config`` file under the flags
    typed); ``--csv`` without ``--summary`` writes the summary beside it."""
    config = load_run(RollConfig, args)  # refused before pybullet loads
    from sim.scenarios.roll import RollOutputs

    summary = args.summary or (None if args.csv is None else args.csv.with_suffix(".json"))
    return config, RollOutputs(record=args.record, csv=args.csv, plot=args.plot, summary=summary)
