"""The error boundary of ``rolltrack``: every failure becomes one line and a documented exit code.

`EXIT_CODES` is the table the README shows. `exit_code` maps an exception to its code and its
one-line message; `sim.cli.main` calls it for anything a subcommand raises, so no traceback
reaches a user unless ``rolltrack --debug`` asks for it. Messages are clipped (an echoed
100,000-character argument stays one short line), and a library error that names its
parameter (an ``parameter`` attribute, e.g. ``multi``) gets the command's flag (``--multi``).

`ascii_streams` lets stdout and stderr print on a terminal that cannot show θ or °: they are
spelled out (``theta``, ``deg``) instead of failing after the work is done.
"""

from __future__ import annotations

import codecs
import re
from collections.abc import Sequence
from typing import Protocol, TextIO

from protocol.checker.coordinator import WorkerDiedError
from protocol.checker.markov import IncompleteError
from protocol.guard import BudgetError, Interrupted
from protocol.system import StateLimitError

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_CODES",
    "EXIT_INTERNAL",
    "EXIT_INTERRUPTED",
    "EXIT_OK",
    "EXIT_STOPPED",
    "EXIT_VIOLATED",
    "Options",
    "ascii_streams",
    "exit_code",
    "flag_for",
    "one_line",
]

EXIT_OK = 0
EXIT_VIOLATED = 1
EXIT_BAD_INPUT = 2
EXIT_STOPPED = 3
EXIT_INTERNAL = 4
EXIT_INTERRUPTED = 130

EXIT_CODES: dict[int, str] = {
    EXIT_OK: "success: every property holds, the loop stayed upright, the plan passes",
    EXIT_VIOLATED: "a negative answer: a property is violated, the loop fell, a plan fails a check",
    EXIT_BAD_INPUT: "bad input: a bad or out-of-range value, flags that conflict, a file that "
    "cannot be read or written (one line on stderr)",
    EXIT_STOPPED: "stopped before an answer by a limit: --max-states, --max-seconds, "
    "--max-memory, or the machine's memory (a partial report: what was decided)",
    EXIT_INTERNAL: "an internal error, a bug in rolltrack (one line; rolltrack --debug shows "
    "the traceback)",
    EXIT_INTERRUPTED: "interrupted by Ctrl-C (a partial report where there is one)",
}
"""Every exit code ``rolltrack`` returns, and what it means."""

MAX_MESSAGE = 240
"""Characters of an error message shown; the rest is summarised."""

_ASCII = {
    "θ": "theta",
    "°": " deg",
    "α": "alpha",
    "β": "beta",
    "γ": "gamma",
    "≤": "<=",
    "≥": ">=",
    "→": "->",
    "←": "<-",
    "×": "x",
    "±": "+/-",
    "–": "-",
    "—": "--",
    "…": "...",
    "²": "^2",
    "√": "sqrt",
    "∞": "inf",
    "’": "'",
}


def _spell_out(err: UnicodeError) -> tuple[str, int]:
    if not isinstance(err, UnicodeEncodeError):
        raise err
    text = err.object[err.start : err.end]
    return "".join(_ASCII.get(ch, "?") for ch in text), err.end


codecs.register_error("rolltrack-ascii", _spell_out)


def ascii_streams(*streams: TextIO) -> None:
    """Spell out what ``streams`` cannot encode (θ -> theta) instead of failing."""
    for stream in streams:
        encoding = getattr(stream, "encoding", None) or "utf-8"
        try:
            "θ°█".encode(encoding)
        except (UnicodeEncodeError, LookupError):
            reconfigure = getattr(stream, "reconfigure", None)
            if reconfigure is not None:
                reconfigure(errors="rolltrack-ascii")


def one_line(message: str) -> str:
    """The first line of ``message``, clipped to `MAX_MESSAGE` characters."""
    first = message.strip().splitlines()[0] if message.strip() else ""
    if len(first) <= MAX_MESSAGE:
        return first
    return f"{first[: MAX_MESSAGE - 40]}... ({len(first):,} characters in all)"


class _Option(Protocol):
    @property
    def dest(self) -> str: ...
    @property
    def option_strings(self) -> Sequence[str]: ...


class Options(Protocol):
    """A command's options, as `flag_for` reads them: an ``argparse.ArgumentParser`` is one
    (its ``_actions``, each with the ``dest`` it sets and its ``option_strings``). A protocol,
    so that argparse stays in the CLI layer (`sim.cli`, `sim.commands`)."""

    @property
    def _actions(self) -> Sequence[_Option]: ...


def flag_for(parser: Options | None, parameter: str) -> str | None:
    """The option of ``parser`` that sets ``parameter`` (its longest spelling), if any."""
    if parser is None:
        return None
    for action in parser._actions:
        if action.dest == parameter and action.option_strings:
            return max(action.option_strings, key=len)
    return None


FIELD = re.compile(r"`(\w+)`")
"""How the library names a configuration field inside a sentence, in backquotes (the library
says "`steps` must be 1..12"); the command line says the flag that sets it (`with_flags`)."""


def with_flags(message: str, parser: Options | None) -> str:
    """``message`` with each backquoted field that ``parser`` has a flag for said as the flag
    (``--steps must be 1..12``); a field it has no flag for keeps its name."""
    return FIELD.sub(lambda m: flag_for(parser, m[1]) or m[1], message)


def _with_flag(message: str, err: BaseException, parser: Options | None) -> str:
    message = with_flags(message, parser)
    parameter = getattr(err, "parameter", None)
    if not isinstance(parameter, str):
        return message
    flag = flag_for(parser, parameter)
    if flag is None:
        return message
    pattern = re.compile(rf"\b{re.escape(parameter)}(=True)?\b")
    if pattern.search(message):
        return pattern.sub(flag, message, count=1)
    return f"{flag}: {message}"


def _stopped(err: BaseException) -> str | None:
    partial = getattr(err, "partial", None)
    states = getattr(partial, "states", None)
    graph = getattr(partial, "graph", None)
    count = states if isinstance(states, int) else len(graph) if graph is not None else None
    return None if count is None else f"after {count:,} states"


def exit_code(
    err: BaseException,
    input_errors: tuple[type[BaseException], ...],
    parser: Options | None = None,
) -> tuple[int, str]:
    """The exit code of ``err`` and the one line to print (``input_errors``: bad input)."""
    text = str(err) or type(err).__name__
    if isinstance(err, KeyboardInterrupt):
        where = _stopped(err) if isinstance(err, Interrupted) else None
        return EXIT_INTERRUPTED, "interrupted" + (f" {where}" if where else "")
    if isinstance(err, BudgetError):
        return EXIT_STOPPED, one_line(f"{text}: raise the budget or ask for less")
    if isinstance(err, MemoryError):
        return EXIT_STOPPED, (
            "ran out of memory before an answer: ask for less (a smaller --modules), or give "
            "--max-states or --max-memory to stop early with a partial report"
        )
    if isinstance(err, StateLimitError):
        return EXIT_STOPPED, one_line(
            f"the model outgrew its state tables ({text}): ask for less (smaller budgets, "
            "fewer modules)"
        )
    if isinstance(err, WorkerDiedError):
        return EXIT_STOPPED, one_line(
            f"{text} (the machine's memory, most often): give --max-memory to stop early with a "
            "partial report, or fewer --workers"
        )
    if isinstance(err, RecursionError):
        return EXIT_STOPPED, "the input nests too deeply for the stack: ask for less"
    if isinstance(err, IncompleteError):
        return EXIT_STOPPED, one_line(_with_flag(text, err, parser))
    if isinstance(err, input_errors):
        return EXIT_BAD_INPUT, one_line(_with_flag(text, err, parser))
    if isinstance(err, OSError):
        where = f"{err.filename}: " if err.filename else ""
        return EXIT_BAD_INPUT, one_line(f"{where}{err.strerror or text}")
    if isinstance(err, OverflowError):
        return EXIT_BAD_INPUT, one_line(f"a number is out of range ({text})")
    return EXIT_INTERNAL, one_line(
        f"internal error ({type(err).__name__}: {text}); this is a bug, rolltrack --debug "
        "shows the traceback"
    )
