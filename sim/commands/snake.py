"""``rolltrack sim snake``: a snake on its side curls into a loop, stands up and rolls away.

Mounted by `sim.commands.sim` beside ``recover``, its flags generated from
`sim.scenarios.configs.SnakeConfig` (`sim.commands.program.add_program_scenario`); pybullet is
imported only when it runs. Bad input (an odd size, a bend or curl time out of range, an
unsafe program field) is one line and exit code 2, before pybullet loads; a run whose loop is
not rolling at the end exits 1.
"""

from __future__ import annotations

import argparse
import sys

from sim.commands.program import add_program_scenario
from sim.commands.scenario import (
    check_display,
    check_files,
    load_run,
    outputs_of,
    report,
    save_run,
)
from sim.scenarios.configs import SnakeConfig

__all__ = ["register_snake"]


def register_snake(scenarios: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``snake`` to the ``sim`` subcommands."""
    snake = add_program_scenario(
        scenarios,
        "snake",
        SnakeConfig,
        help="a snake lying on its side curls into a loop, stands itself up and rolls away",
        description="Section 7.3: a chain of N modules lies on its side; a broadcast Curl(N) "
        "bends every module's pitch and yaw to the regular N-gon's until the free ends meet "
        "and latch; the verified program on every module then detects the loop, learns its "
        "size, elects a leader, sees it lies flat, stands it up and rolls. Exit 0 only if the "
        "loop is rolling at the end (within the stated bound).",
    )
    snake.set_defaults(handler=_snake)


def _snake(args: argparse.Namespace) -> int:
    check_display(args)
    config = load_run(SnakeConfig, args)
    outputs = outputs_of(args)
    check_files(args, outputs)
    from sim.scenarios.snake import run

    result = run(config, outputs, gui=args.gui)
    save_run(args, config)
    report(result, args.format, config)
    if not result.success:
        print(f"rolltrack: {result.failure()}", file=sys.stderr)
        return 1
    return 0
