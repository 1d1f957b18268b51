"""``rolltrack sim snake``: a snake on its side curls into a loop, stands up and rolls away.

Mounted by `sim.commands.program` beside ``recover``; pybullet is imported only when it runs.
Bad input (an odd size, a bend or curl time out of range, an unsafe program field) is one line
and exit code 2, before pybullet loads; a run whose loop is not rolling at the end exits 1.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

from sim.commands.program import (
    SIDES,
    ProgramCommandError,
    _check_display,
    _common,
    _loop,
    _outputs,
    _print,
)

__all__ = ["register_snake"]

MAX_BEND = 30.0
"""`sim.scenarios.snake.MAX_BEND`, here so that bad input is refused before pybullet loads (a
test holds them equal)."""
MAX_CURL_SECONDS = 60.0


def register_snake(scenarios: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``snake`` to the ``sim`` subcommands."""
    snake = scenarios.add_parser(
        "snake",
        help="a snake lying on its side curls into a loop, stands itself up and rolls away",
        description="Section 7.3: a chain of N modules lies on its side; a broadcast Curl(N) "
        "bends every module's pitch and yaw to the regular N-gon's until the free ends meet "
        "and latch; the verified program on every module then detects the loop, learns its "
        "size, elects a leader, sees it lies flat, stands it up and rolls. Exit 0 only if the "
        "loop is rolling at the end (within the stated bound).",
    )
    _loop(snake)
    snake.add_argument("--side", choices=SIDES, default="left", help="the faces it lies on")
    snake.add_argument(
        "--bend",
        type=float,
        default=0.0,
        metavar="DEG",
        help=f"start with every pitch and yaw bent by up to DEG (seeded, 0..{MAX_BEND:g})",
    )
    snake.add_argument(
        "--curl-seconds",
        type=float,
        default=None,
        metavar="S",
        help="seconds the curl's ramp takes (default 2)",
    )
    snake.add_argument(
        "--seconds", type=float, default=None, metavar="S", help="time bound (default: stated)"
    )
    _outputs(snake)
    snake.set_defaults(handler=_snake)


def _snake(args: argparse.Namespace) -> int:
    _check_display(args)
    common = _common(args)
    if not (math.isfinite(args.bend) and 0 <= args.bend <= MAX_BEND):
        raise ProgramCommandError(f"--bend must be in [0, {MAX_BEND:g}] degrees, got {args.bend}")
    curl = args.curl_seconds
    if curl is not None and not (math.isfinite(curl) and 0 < curl <= MAX_CURL_SECONDS):
        raise ProgramCommandError(
            f"--curl-seconds must be in (0, {MAX_CURL_SECONDS:g}], got {curl}"
        )
    if args.seconds is not None and not (math.isfinite(args.seconds) and args.seconds > 0):
        raise ProgramCommandError(f"--seconds must be positive, got {args.seconds}")
    from sim.scenarios.config import ScenarioError
    from sim.scenarios.snake import run

    options: dict[str, Any] = common | {
        "side": args.side,
        "bend": args.bend,
        "seconds": args.seconds,
    }
    if curl is not None:
        options["curl_seconds"] = curl
    try:
        result = run(**options)
    except ScenarioError as err:
        raise ProgramCommandError(str(err)) from None
    _print(result, args.format)
    if not result.success:
        print(f"rolltrack: {result.failure()}", file=sys.stderr)
        return 1
    return 0
