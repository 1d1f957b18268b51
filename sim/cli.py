"""The ``rolltrack`` command: mounts each layer's subcommands; heavy imports wait for use.

Every subcommand module exposes ``register(subparsers)`` (adding parsers whose defaults carry a
``handler(args) -> int``) and ``INPUT_ERRORS``, the exception types that mean bad input.
`main` is the one error boundary: whatever a handler raises becomes one line on stderr and an
exit code of `sim.errors.EXIT_CODES` (0 ok, 1 violated, 2 bad input, 3 stopped by a limit,
4 internal error, 130 Ctrl-C); ``rolltrack --debug`` adds the traceback.

Around every handler a `protocol.guard.Guard` is in force: progress bars on stderr for the
long loops underneath, and a memory budget (``--max-memory`` where a command takes it, else
80% of the machine) that stops an exploration with a partial report instead of dying. A caller
that runs `main` inside its own guard (a test) bounds it by that guard's budgets too.
The handler sees ``args.given_flags``: the options typed on the command line
(`protocol.commands.guard.given`), so conflicting flags can be refused.
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
import threading
import time
import traceback
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

from protocol.commands.guard import OptionError
from protocol.commands.progress import Bars
from protocol.guard import Guard, current, default_max_memory_mb, guarded
from sim.errors import EXIT_BAD_INPUT, EXIT_INTERRUPTED, ascii_streams, exit_code

__all__ = ["COMMAND_MODULES", "UsageError", "build_parser", "main"]

COMMAND_MODULES: tuple[str, ...] = (
    "protocol.commands.topologies",
    "specs.commands.check",
    "specs.commands.analyze",
    "specs.commands.export",
    "sim.commands.simulate",
    "kinematics.commands",
    "sim.commands.demo",
    "sim.commands.sim",
    "sweep.commands",
)
"""Subcommand modules, in the order their commands appear in ``rolltrack --help``."""


class UsageError(Exception):
    """Bad command-line usage (argparse's complaints), reported in one line."""


class _Parser(argparse.ArgumentParser):
    """argparse, reporting errors by exception and taking no abbreviated flags (so the flags
    typed can be told apart: `given_flags`)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{self.prog}: {message}")


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("rolltrack")
    except PackageNotFoundError:
        return "unknown"


def build_parser() -> tuple[argparse.ArgumentParser, tuple[type[Exception], ...]]:
    """The full parser and the exception types that mean bad input."""
    parser = _Parser(
        prog="rolltrack",
        description="Verified protocols and simulation of a self-recovering modular rolling track.",
        epilog="exit codes: 0 ok, 1 a property violated (or the loop fell), 2 bad input, "
        "3 stopped by a limit before an answer, 4 internal error, 130 interrupted",
    )
    parser.add_argument("--version", action="version", version=f"rolltrack {_version()}")
    parser.add_argument("--debug", action="store_true", help="show the traceback of an error")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    errors: list[type[Exception]] = [UsageError, OptionError]
    for name in COMMAND_MODULES:
        module = importlib.import_module(name)
        module.register(sub)
        errors.extend(module.INPUT_ERRORS)
    from protocol.commands.topologies import use_checkers
    from specs.loop_models import TOPOLOGY_CHECKERS

    use_checkers(sub, TOPOLOGY_CHECKERS)  # the checks of `topologies --check`, handed in
    for p in _parsers(parser):
        for action in p._actions:
            if action.type is Path:  # every file argument refuses '' (Path('') is the folder .)
                action.type = _path
    return parser, tuple(errors)


def _parsers(parser: argparse.ArgumentParser) -> list[argparse.ArgumentParser]:
    """``parser`` and every subcommand parser under it."""
    found = [parser]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for child in dict.fromkeys(action.choices.values()):
                found += _parsers(child)
    return found


def _path(text: str) -> Path:
    if not text.strip() or "\0" in text:
        raise argparse.ArgumentTypeError(f"needs a file or folder name, got {text[:40]!r}")
    return Path(text)


def parser_chain(
    parser: argparse.ArgumentParser, args: argparse.Namespace
) -> list[argparse.ArgumentParser]:
    """The parsers ``args`` went through, from ``rolltrack`` down to the subcommand's."""
    chain = [parser]
    while True:
        sub = next(
            (a for a in chain[-1]._actions if isinstance(a, argparse._SubParsersAction)), None
        )
        name = None if sub is None else getattr(args, sub.dest, None)
        if sub is None or name not in sub.choices:
            return chain
        chain.append(sub.choices[name])


def _typed(option: str, words: Sequence[str]) -> bool:
    if option.startswith("--"):
        return any(w == option or w.startswith(option + "=") for w in words)
    return any(w.startswith(option) and not w.startswith("--") for w in words)


def given_flags(chain: Sequence[argparse.ArgumentParser], words: Sequence[str]) -> frozenset[str]:
    """The destinations of the options typed in ``words`` (before a ``--``)."""
    words = list(words[: words.index("--")] if "--" in words else words)
    return frozenset(
        action.dest
        for p in chain
        for action in p._actions
        if any(_typed(option, words) for option in action.option_strings)
    )


class _Session:
    """What the boundary knows of the run so far (for the wording of its one line)."""

    def __init__(self) -> None:
        self.input_errors: tuple[type[BaseException], ...] = (UsageError, OptionError)
        self.leaf: argparse.ArgumentParser | None = None


def _run(words: list[str], session: _Session) -> int:
    parser, session.input_errors = build_parser()
    args = parser.parse_args(words)
    chain = parser_chain(parser, args)
    session.leaf = chain[-1]
    args.given_flags = given_flags(chain, words)
    args.words = words  # what traces record, so `rolltrack replay` can rebuild the model
    bars = Bars()
    guard = Guard(
        max_memory_mb=_memory_budget(args),
        max_seconds=_time_budget(),
        report=bars,
        on_interrupt=_ignore_interrupts,
    )
    previous = signal.getsignal(signal.SIGINT)
    try:
        with guarded(guard):
            code: int = args.handler(args)
    finally:
        bars.close()
        if previous is not None and threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGINT, previous)
    return code


def _memory_budget(args: argparse.Namespace) -> float:
    """``--max-memory``, else the caller's budget (a guard in force), else the machine's."""
    given_limit = getattr(args, "max_memory", None)
    outer = current()
    inherited = outer.max_memory_mb if outer is not None else None
    limits = [x for x in (given_limit, inherited) if x is not None]
    return min(limits) if limits else default_max_memory_mb()


def _time_budget() -> float | None:
    """What remains of the caller's time budget (a guard in force around `main`), if any."""
    outer = current()
    if outer is None or outer.max_seconds is None:
        return None
    return max(0.0, outer.max_seconds - (time.perf_counter() - outer.started))


def _ignore_interrupts() -> None:
    """After a first Ctrl-C, further ones are ignored while the partial report is printed."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``rolltrack`` with ``argv`` (the command line when None); return the exit code."""
    script = argv is None
    words = list(sys.argv[1:] if argv is None else argv)
    debug = bool(os.environ.get("ROLLTRACK_DEBUG")) or "--debug" in words[:1]
    ascii_streams(sys.stdout, sys.stderr)
    session = _Session()
    try:
        return _run(words, session)
    except SystemExit as stop:  # --help, --version
        return stop.code if isinstance(stop.code, int) else EXIT_BAD_INPUT
    except BrokenPipeError:
        # Output piped into `head` and the reader left: not an error.
        sys.stderr.close()
        return 0
    except BaseException as err:
        if script:  # a second Ctrl-C while reporting (or at exit) must not add a traceback
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        code, message = exit_code(err, session.input_errors, session.leaf)
        if debug:
            traceback.print_exc()
        kind = "" if code == EXIT_INTERRUPTED else "error: "
        print(f"rolltrack: {kind}{message}", file=sys.stderr)
        return code
    finally:
        if script:
            signal.signal(signal.SIGINT, signal.SIG_IGN)


if __name__ == "__main__":
    raise SystemExit(main())
