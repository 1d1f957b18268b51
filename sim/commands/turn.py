"""``rolltrack sim turn``: the loop rolls, gets TURN, and turns by the roll twist (section 5).

Registered by `sim.commands.sim`, its flags generated from `sim.scenarios.configs.TurnConfig`
but for three the field's type cannot spell: ``--counter-balance on|off``, ``--weak-motors
on|off`` and ``--paper-switch`` (``switch_at_landing`` off), declared here with the field's
help and default. Every option is checked before pybullet is imported; bad input is one line
and exit code 2. Exit 0 when the loop turned for ``--seconds`` without falling, 1 when it fell
(or never rolled).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from protocol.commands.options import add_config_files, add_options
from sim.commands.scenario import (
    add_on_off,
    add_program,
    check_files,
    load_run,
    outputs_of,
    report,
    save_run,
)
from sim.scenarios.configs import TurnConfig

__all__ = ["register_turn"]


def register_turn(scenarios: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``turn`` to the ``sim`` subcommands."""
    p = scenarios.add_parser(
        "turn",
        help="turning while rolling: the module program switches to the roll twist on TURN",
        description="The loop stands on a module and every module runs the verified program; "
        "once it rolls a TURN command is broadcast and each module twists its roll joint by "
        "gamma as it becomes one of the next two to land (section 5). Prints the heading rate "
        "(deg/s, deg/m), the turning radius, whether it fell and the connector loads. Exit 0 "
        "if it turned for --seconds without falling, 1 if it fell.",
    )
    add_options(p, TurnConfig)
    add_on_off(p, TurnConfig, "counter_balance")
    add_on_off(p, TurnConfig, "weak_motors")
    p.add_argument(
        "--paper-switch",
        dest="switch_at_landing",
        action="store_false",
        default=argparse.SUPPRESS,
        help="the paper's program: a command switches the gait even mid-fall "
        "(switch_at_landing off)",
    )
    add_program(p)
    p.add_argument("--record", type=Path, metavar="FILE", help="write a .gif or .mp4")
    p.add_argument("--csv", type=Path, metavar="FILE", help="write the trajectory as CSV")
    p.add_argument("--summary", type=Path, metavar="FILE", help="write the JSON summary")
    p.add_argument("--format", choices=("text", "json"), default="text")
    add_config_files(p, "the run")
    p.set_defaults(handler=_turn)


def _turn(args: argparse.Namespace) -> int:
    config = load_run(TurnConfig, args)
    outputs = outputs_of(args)
    check_files(args, outputs)
    from sim.scenarios.turn import run

    result = run(config, outputs)
    save_run(args, config)
    report(result, args.format, config)
    if result.commanded_at is None:
        print("rolltrack: the loop never rolled, so it never turned", file=sys.stderr)
        return 1
    if result.fell:
        print(f"rolltrack: the loop fell at {result.fell_at:.2f} s", file=sys.stderr)
        return 1
    return 0
