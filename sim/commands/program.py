"""``rolltrack sim recover | complete | faults``: the module program on a simulated loop.

``sim snake`` (`sim.commands.snake`) and ``sim turn`` (`sim.commands.turn`) run the program too
and share these helpers.

Mounted by `sim.commands.sim` (one call, `register_program_scenarios`). The flags are
generated from each scenario's configuration (`sim.scenarios.configs.RecoverConfig`,
`CompleteConfig`, `FaultsConfig`; `sim.commands.scenario`); pybullet is imported only when a
subcommand runs. Bad input -- an odd size, a table with no plan for that size, an unsafe
program configuration (`protocol.controller.ControllerError`, naming the field) -- is one line
and exit code 2; a run that does not end as it should (no recovery within the bound, a fault
not handled as the checker says) exits 1.
"""

from __future__ import annotations

import argparse
import sys

from protocol.commands.options import add_config_files, add_options
from sim.commands.scenario import (
    ProgramCommandError,
    add_fault,
    add_outputs,
    add_program,
    check_display,
    check_files,
    load_run,
    outputs_of,
    report,
    save_run,
)
from sim.scenarios.configs import CompleteConfig, FaultsConfig, ProgramLoopConfig, RecoverConfig

__all__ = ["ProgramCommandError", "add_program_scenario", "register_program_scenarios"]


def add_program_scenario(
    scenarios: argparse._SubParsersAction[argparse.ArgumentParser],
    name: str,
    cls: type[ProgramLoopConfig],
    *,
    help: str,
    description: str,
) -> argparse.ArgumentParser:
    """The parser of a program scenario: its configuration's flags, ``--program``, the
    outputs and the run files."""
    p = scenarios.add_parser(name, help=help, description=description)
    add_options(p, cls)
    add_program(p)
    add_outputs(p)
    add_config_files(p, "the run")
    return p


def register_program_scenarios(
    scenarios: argparse._SubParsersAction[argparse.ArgumentParser],
) -> None:
    """Add ``recover``, ``complete`` and ``faults`` to the ``sim`` subcommands."""
    recover = add_program_scenario(
        scenarios,
        "recover",
        RecoverConfig,
        help="a loop lying flat stands itself up by the verified module program",
        description="The loop starts flat on the floor; every module runs the verified program "
        "(loop detection, ring size, election, hop-counted recovery, modes); it stands up and "
        "rolls away. Exit 0 if it stood and rolled a module length within the stated bound.",
    )
    recover.set_defaults(handler=_recover)
    complete = add_program_scenario(
        scenarios,
        "complete",
        CompleteConfig,
        help="roll, knocked flat, stand up, roll, TURN, ROLL: one run, one video",
        description="One run without reloading: the loop rolls, a push knocks it flat, the "
        "program stands it up, it rolls, gets TURN (turns: gamma 5, sim.turning) and ROLL.",
    )
    complete.set_defaults(handler=_complete)
    faults = add_program_scenario(
        scenarios,
        "faults",
        FaultsConfig,
        help="a recovery with a fault: a connector breaks, a module restarts, messages are lost",
        description="A recovery with one fault; prints what the program did beside what the "
        "checker says it does. Exit 0 if the loop stood and rolled after the fault (break: if "
        "every module went IDLE as the checker says), else 1.",
    )
    add_fault(faults, FaultsConfig)
    faults.set_defaults(handler=_faults)


def _recover(args: argparse.Namespace) -> int:
    check_display(args)
    config = load_run(RecoverConfig, args)
    outputs = outputs_of(args)
    check_files(args, outputs)
    from sim.scenarios.recover import run

    result = run(config, outputs, gui=args.gui)
    save_run(args, config)
    report(result, args.format, config)
    if not result.success:
        print("rolltrack: the loop did not stand up and roll within the bound", file=sys.stderr)
        return 1
    return 0


def _complete(args: argparse.Namespace) -> int:
    check_display(args)
    config = load_run(CompleteConfig, args)
    outputs = outputs_of(args)
    check_files(args, outputs)
    from sim.scenarios.complete import run

    result = run(config, outputs, gui=args.gui)
    save_run(args, config)
    report(result, args.format, config)
    if not result.success:
        print(f"rolltrack: the run stopped in phase {result.failed_phase}", file=sys.stderr)
        return 1
    return 0


def _faults(args: argparse.Namespace) -> int:
    check_display(args)
    config = load_run(FaultsConfig, args, positional=("fault",))
    outputs = outputs_of(args)
    check_files(args, outputs)
    from sim.scenarios.faults import run

    result = run(config, outputs, gui=args.gui)
    save_run(args, config)
    report(result, args.format, config)
    if not result.passed:
        if result.fault == "break":
            print("rolltrack: the program did not do what the checker says", file=sys.stderr)
        else:
            print("rolltrack: the loop did not stand and roll after the fault", file=sys.stderr)
        return 1
    return 0
