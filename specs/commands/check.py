"""``rolltrack check MODEL``: exhaustive checking of a registered model, from the command line.

Progress goes to stderr, a summary table (or ``--format json``) to stdout. The shortest trace
of each violated property is printed as numbered text, and ``--trace out.svg`` writes the
first one as a message sequence chart. Exit code 1 when a property is violated, 2 on bad input,
3 when a limit (``--max-states``, ``--max-seconds``, ``--max-memory``) stopped the search with
properties undecided, 130 on Ctrl-C (after the partial table).

The flags are generated from the model's configuration (`specs.commands.models`) and the
checker run's (`specs.config.CheckConfig`). ``--config run.toml`` reads both from a file
(`specs.run.RunConfig`: ``model``, ``[options]``, ``[check]``; flags typed beside it win),
``--save-config run.toml`` writes the run's, and every ``--format json`` result records it
under ``config``, so a run can be saved, shared and re-run.

Every model honours every common flag or refuses it: ``--modules`` within the model's range
(`specs.registry.ModelSpec`), and a typed ``--modules``, ``--topology``, ``--network`` or
``--delay`` that the built model does not use is refused (the model is compared with what was
asked), so no flag is silently ignored.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from protocol.checker import ReductionError, Result, SymmetryError, render_text
from protocol.checker.frontier import CoreError
from protocol.checker.msc import write_msc
from protocol.checker.parallel import ParallelError
from protocol.commands.guard import OptionError, check_outputs
from protocol.commands.options import (
    add_config_files,
    add_options,
    config_from,
    flag_error,
    save_config,
)
from protocol.config import ConfigError, load_mapping
from protocol.guard import Interrupted
from protocol.network import NetworkError
from protocol.plan import PlanError
from protocol.topology import TopologyError
from specs.commands.models import add_model_options, model_config
from specs.config import MAX_DEADLINE, MAX_TICKS, CheckConfig
from specs.registry import Built, SpecError, get, models
from specs.run import RunConfig

__all__ = ["INPUT_ERRORS", "MAX_DEADLINE", "MAX_TICKS", "register"]

INPUT_ERRORS: tuple[type[Exception], ...] = (
    SpecError,
    NetworkError,
    TopologyError,
    SymmetryError,
    PlanError,
    ReductionError,
    ConfigError,
    CoreError,
    ParallelError,
)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "check",
        help="exhaustively check a registered model",
        description="Exhaustively check a model: every schedule, every outcome. "
        "rolltrack check --config run.toml runs a saved run.",
    )
    add_config_files(p, "the model, its options and the check")
    p.set_defaults(handler=_check, spec=None)
    models_sub = p.add_subparsers(dest="model", metavar="MODEL", parser_class=type(p))
    for spec in models().values():
        m = models_sub.add_parser(spec.name, help=spec.summary, description=spec.summary)
        add_model_options(m, spec)
        add_options(m, CheckConfig)
        m.add_argument(
            "--trace", type=Path, metavar="OUT.svg", help="write the first violation as a chart"
        )
        m.add_argument("--format", choices=("text", "json"), default="text")
        add_config_files(m, "the model, its options and the check")
        m.set_defaults(handler=_check, spec=spec)


INCOMPLETE = 3
"""Exit code when a limit stopped the search before every property was decided."""

INTERRUPTED = 130
"""Exit code on Ctrl-C (after the partial table)."""


def _run_config(args: argparse.Namespace) -> RunConfig:
    """The run of the command line: a ``--config`` file under the typed flags, validated."""
    path: Path | None = getattr(args, "config", None)
    data: dict[str, Any] = {} if path is None else load_mapping(path)
    if path is not None:
        name = data.get("model")
        if args.spec is None:
            if not isinstance(name, str):
                raise SpecError(f"--config {path}: model needs a model's name, got {name!r}")
            args.spec = get(name)
        elif name is not None and name != args.spec.name:
            raise SpecError(f"--config {path} is a run of {name!r}, not of {args.spec.name!r}")
        RunConfig.from_mapping({**data, "model": args.spec.name}, where=f"--config {path}")
    if args.spec is None:
        raise OptionError("check needs a MODEL (or --config RUN.toml)")
    given = getattr(args, "given_flags", None) if path is not None else None
    base = (lambda key: data.get(key, {})) if path is not None else (lambda key: None)
    checked = config_from(CheckConfig, args, base=base("check"), given=given)
    return RunConfig(
        model=args.spec.name,
        options=model_config(args, args.spec, base("options")),
        check=checked,
    )


def _check(args: argparse.Namespace) -> int:
    run = _run_config(args)
    trace: Path | None = getattr(args, "trace", None)
    args.format = getattr(args, "format", "text")
    check_outputs([("--trace", trace), ("--save-config", getattr(args, "save_config", None))])
    try:
        built = run.build()
    except ConfigError as err:  # a property selection the model does not have
        raise flag_error(CheckConfig, err) from None
    args.run = run
    try:
        result = run.run(built)
    except Interrupted as stop:
        print(_table(args, built, stop.partial))
        print(f"interrupted: the table above is partial, exit {INTERRUPTED}", file=sys.stderr)
        return INTERRUPTED
    save_config(getattr(args, "save_config", None), run.to_mapping())  # only once it ran
    violated = result.violations
    if args.format == "json":
        print(json.dumps(_json(args, built, result), indent=2))
    else:
        print(_table(args, built, result))
        for d in violated:
            if d.trace is not None:
                print()
                print(
                    render_text(
                        built.system,
                        d.trace,
                        title=f"{d.name} ({d.kind.value}): {d.detail or 'violated'}",
                    )
                )
    first = next((d for d in violated if d.trace is not None), None)
    if trace is not None and first is not None and first.trace is not None:
        try:
            write_msc(built.system, first.trace, trace, title=f"{args.spec.name}: {first.name}")
        except OSError as err:
            raise SpecError(f"--trace {trace}: {err.strerror or err}") from None
        print(f"\nchart written to {trace}", file=sys.stderr)
    if violated:
        return 1
    if not result.complete:
        print(
            f"incomplete ({result.stopped}): some properties are undecided, exit {INCOMPLETE}",
            file=sys.stderr,
        )
        return INCOMPLETE
    return 0


def _table(args: argparse.Namespace, built: Built, r: Result) -> str:
    head = (
        f"model {args.spec.name}: {built.description}"
        if built.description
        else f"model {args.spec.name}"
    )
    stats = (
        f"states {r.states:,}  transitions {r.transitions:,}  depth {r.depth}  "
        f"{r.seconds:.2f} s ({r.states_per_second:,.0f} states/s)  "
        f"{'complete' if r.complete else 'INCOMPLETE: ' + str(r.stopped)}"
    )
    if r.symmetry_order > 1:
        stats += f"  symmetry order {r.symmetry_order}"
    por = r.exploration.reduction if r.exploration is not None else None
    if por is not None:
        stats += f"  por: ample sets in {por.stats.reduced:,} states"
    rows = [("property", "kind", "verdict", "trace")]
    for d in r.discoveries.values():
        length = (
            ""
            if d.trace is None
            else f"{len(d.trace)} steps" + (" (lasso)" if d.trace.is_lasso else "")
        )
        rows.append((d.name, d.kind.value, d.status, length))
    widths = [max(len(row[i]) for row in rows) for i in range(4)]
    lines = [head, stats, ""]
    lines += [
        "  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)).rstrip() for row in rows
    ]
    return "\n".join(lines)


def _json(args: argparse.Namespace, built: Built, r: Result) -> dict[str, Any]:
    from specs.traces import trace_json

    out = {
        "format": "rolltrack/traces",
        "version": 1,
        "command": list(getattr(args, "words", [])),
        "model": args.spec.name,
        "config": args.run.to_mapping(),
        "description": built.description,
        **r.summary(),
    }
    out["traces"] = {  # structured and replayable: rolltrack replay FILE
        d.name: {"verdict": d.status, "kind": d.kind.value, **trace_json(built.system, d.trace)}
        for d in r.discoveries.values()
        if d.trace is not None and d.status == "violated"
    }
    return out
