"""``rolltrack sim turn``: the loop rolls, gets TURN, and turns by the roll twist (section 5).

Registered by `sim.commands.sim`. Every option is checked before pybullet is imported; bad
input is one line and exit code 2 (`sim.commands.program.ProgramCommandError`). Exit 0 when
the loop turned for ``--seconds`` without falling, 1 when it fell (or never rolled).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from sim.commands.program import MAX_MODULES, ProgramCommandError

__all__ = ["CONNECTOR_CHOICES", "MAX_GAMMA", "MAX_TURN_SECONDS", "register_turn"]

MAX_GAMMA = 90.0
"""|gamma| beyond this takes a roll joint at 90 +- gamma past SuperBot's [0, 180]
(`kinematics.turning.GAMMA_LIMIT`; a test holds them equal)."""
MAX_TURN_SECONDS = 600.0
"""Simulated seconds of turning a run may ask for (ten minutes: a loop circles in under one;
a 10-module run with springs is about real time)."""
CONNECTOR_CHOICES = ("rigid", "soft", "softer")
"""`sim.compliance.COMPLIANCES`, here so that bad input is refused before pybullet loads."""


def _on_off(value: str) -> bool:
    if value not in ("on", "off"):
        raise argparse.ArgumentTypeError(f"expected on or off, got {value!r}")
    return value == "on"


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
    p.add_argument("--modules", "-n", type=int, default=6, metavar="N", help="even, 6..16")
    p.add_argument("--gamma", type=float, default=10.0, metavar="G", help="the roll twist, degrees")
    p.add_argument(
        "--counter-balance",
        type=_on_off,
        default=True,
        metavar="on|off",
        help="twist the diagonal pair n/2+1, n/2+2 the other way (default on, as the paper)",
    )
    p.add_argument(
        "--weak-motors",
        type=_on_off,
        default=False,
        metavar="on|off",
        help="halve the joint torque in TURN (section 7.1; the share is a guess)",
    )
    p.add_argument(
        "--connectors",
        choices=CONNECTOR_CHOICES,
        default="rigid",
        help="rigid (pybullet's fixed constraint) or springs: soft 5000 N/m, 50 N m/rad; "
        "softer a quarter of it (sim.compliance; guesses)",
    )
    p.add_argument(
        "--seconds", type=float, default=8.0, metavar="S", help="simulated seconds of turning"
    )
    p.add_argument(
        "--seed", type=int, default=0, metavar="K", help="when in the rolling cycle TURN comes"
    )
    p.add_argument(
        "--paper-switch",
        action="store_true",
        help="the paper's program: a command switches the gait even mid-fall "
        "(switch_at_landing off)",
    )
    p.add_argument("--record", type=Path, metavar="FILE", help="write a .gif or .mp4")
    p.add_argument("--csv", type=Path, metavar="FILE", help="write the trajectory as CSV")
    p.add_argument("--summary", type=Path, metavar="FILE", help="write the JSON summary")
    p.add_argument("--format", choices=("text", "json"), default="text")
    p.set_defaults(handler=_turn)


def _check(args: argparse.Namespace) -> None:
    n = args.modules
    if n < 6 or n % 2:
        raise ProgramCommandError(f"--modules must be even and at least 6, got {n}")
    if n > MAX_MODULES:
        raise ProgramCommandError(f"--modules {n} is more than the planner plans ({MAX_MODULES})")
    if not (math.isfinite(args.gamma) and abs(args.gamma) <= MAX_GAMMA):
        raise ProgramCommandError(
            f"--gamma must be within +-{MAX_GAMMA:g} degrees (a roll joint stays in [0, 180]), "
            f"got {args.gamma}"
        )
    if not (math.isfinite(args.seconds) and 0 < args.seconds <= MAX_TURN_SECONDS):
        raise ProgramCommandError(
            f"--seconds must be positive and at most {MAX_TURN_SECONDS:g}, got {args.seconds}"
        )
    if args.seed < 0:
        raise ProgramCommandError(f"--seed must be at least 0, got {args.seed}")


def _turn(args: argparse.Namespace) -> int:
    _check(args)
    from sim.scenarios.config import ScenarioError
    from sim.scenarios.turn import run

    summary = args.summary or (None if args.csv is None else args.csv.with_suffix(".json"))
    try:
        result = run(
            modules=args.modules,
            gamma=args.gamma,
            counter_balance=args.counter_balance,
            weak_motors=args.weak_motors,
            connectors=args.connectors,
            seconds=args.seconds,
            seed=args.seed,
            switch_at_landing=not args.paper_switch,
            record=args.record,
            csv=args.csv,
            summary=summary,
        )
    except ScenarioError as err:
        raise ProgramCommandError(str(err)) from None
    if args.format == "json":
        print(json.dumps(result.to_json(), indent=2, default=str))
    else:
        print(result.render())
    if result.commanded_at is None:
        print("rolltrack: the loop never rolled, so it never turned", file=sys.stderr)
        return 1
    if result.fell:
        print(f"rolltrack: the loop fell at {result.fell_at:.2f} s", file=sys.stderr)
        return 1
    return 0
