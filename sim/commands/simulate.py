"""``rolltrack simulate MODEL`` and ``rolltrack replay FILE``: seeded random runs of a registered
model, and traces replayed on the model that produced them.

    rolltrack simulate election --modules 8 --runs 20 --length 400 --seed 3
    rolltrack simulate loop --modules 5 --save walk.json --trace walk.svg
    rolltrack replay walk.json

``simulate`` builds the model exactly as ``check`` does (the same flags, the same property
set), runs ``--runs`` random walks (`protocol.checker.simulate`: each module's outcome drawn as
the step is taken, so big rings are cheap), and prints each property's verdict on the walks: a
violated ``always`` with its shortest violating walk (exit 1), the ``sometimes`` witnessed,
the ``eventually``/``stabilises`` not met at a walk's end (a bounded, incomplete check: not a
violation). ``--save FILE`` writes every trace found as structured JSON (`specs.traces`)
with the command line that built the model; ``replay FILE`` rebuilds that model, replays
each trace step by step (refusing one the model no longer takes) and re-judges it.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from protocol.checker.msc import write_msc
from protocol.checker.properties import Kind, Property
from protocol.checker.trace import Trace, TraceError, render_text
from protocol.commands.guard import check_outputs, read_text
from protocol.commands.options import add_options, config_from
from specs.commands.models import add_model_options, build_model
from specs.registry import Built, SpecError, models
from specs.traces import replay, trace_json
from specs.walks import WalkConfig, walk

__all__ = ["INPUT_ERRORS", "register"]

INPUT_ERRORS: tuple[type[Exception], ...] = (TraceError,)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "simulate",
        help="seeded random runs of a registered model, judged by its properties",
        description="Seeded random walks of a model too big to explore, every property "
        "judged on every state visited (always, sometimes) or at each walk's end.",
    )
    models_sub = p.add_subparsers(dest="model", metavar="MODEL", parser_class=type(p))
    models_sub.required = True
    for spec in models().values():
        m = models_sub.add_parser(spec.name, help=spec.summary, description=spec.summary)
        add_model_options(m, spec)
        add_options(m, WalkConfig)
        m.add_argument("--save", type=Path, metavar="FILE.json", help="write the traces found")
        m.add_argument(
            "--trace", type=Path, metavar="OUT.svg", help="chart the first violation (or witness)"
        )
        m.add_argument("--format", choices=("text", "json"), default="text")
        m.set_defaults(
            handler=_simulate, spec=spec, max_states=None, max_seconds=None, max_memory=None
        )
    r = sub.add_parser(
        "replay",
        help="replay the traces of a simulate --save or check --format json file",
        description="Rebuild the model a trace file names, replay each trace on it, judge it.",
    )
    r.add_argument("file", metavar="FILE", help="a trace file (- for stdin)")
    r.add_argument("--text", action="store_true", help="print each trace as numbered text")
    r.set_defaults(handler=_replay)


def _build(args: argparse.Namespace) -> Built:
    return build_model(args, "simulate")


def _simulate(args: argparse.Namespace) -> int:
    walks = config_from(WalkConfig, args)
    args.walks = walks
    check_outputs([("--save", args.save), ("--trace", args.trace)])
    built = _build(args)
    result = walk(built, walks)
    traces: dict[str, tuple[str, Trace]] = {
        **{name: ("violated", t) for name, t in result.violations.items()},
        **{name: ("witnessed", t) for name, t in result.witnessed.items()},
    }
    rows = []
    for prop in built.properties:
        if prop.name in result.violations:
            verdict = f"violated in {len(result.violations[prop.name])} steps"
        elif prop.name in result.witnessed:
            verdict = f"witnessed in {len(result.witnessed[prop.name])} steps"
        elif prop.name in result.unmet:
            verdict = f"not met at the end of {result.unmet[prop.name]} of {walks.runs} walks"
        elif prop.kind is Kind.SOMETIMES:
            verdict = "not witnessed"
        elif prop.kind is Kind.DEADLOCK:
            verdict = "not judged (walks do not judge stuck states: use check)"
        else:
            verdict = "held on every walk"
        rows.append((prop.name, prop.kind.value, verdict))
    if "channel capacity" in result.violations:
        rows.append(("channel capacity", "always", "violated: a channel overflowed"))
    data = _file(args, built, traces)
    if args.save is not None:
        args.save.write_text(json.dumps(data, indent=1) + "\n")
    first = next((t for verdict, t in traces.values() if verdict == "violated"), None)
    chart = first or next((t for _, t in traces.values()), None)
    if args.trace is not None and chart is not None:
        write_msc(built.system, chart, args.trace, title=f"simulate {args.spec.name}")
    if args.format == "json":
        summary = {"runs": walks.runs, "length": walks.length, "seed": walks.seed}
        verdicts = {name: verdict for name, _, verdict in rows}
        print(json.dumps({**data, **summary, "verdicts": verdicts}, indent=1))
    else:
        print(f"model {args.spec.name}: {built.description}")
        print(f"{walks.runs:,} walks of up to {walks.length:,} steps, seed {walks.seed}")
        width = max(len(name) for name, _, _ in rows)
        for name, kind, verdict in rows:
            print(f"  {name.ljust(width)}  {kind:<10}  {verdict}")
        if first is not None:
            print()
            print(render_text(built.system, first))
    return 1 if result.violations else 0


def _file(
    args: argparse.Namespace, built: Built, traces: dict[str, tuple[str, Trace]]
) -> dict[str, Any]:
    return {
        "format": "rolltrack/traces",
        "version": 1,
        "command": list(args.words),
        "config": {
            "model": args.spec.name,
            "options": args.model_config.to_mapping(),
        },
        "walks": args.walks.to_mapping(),
        "model": args.spec.name,
        "description": built.description,
        "traces": {
            name: {"verdict": verdict, **trace_json(built.system, trace)}
            for name, (verdict, trace) in traces.items()
        },
    }


def _replay(args: argparse.Namespace) -> int:
    from sim.cli import UsageError, build_parser, given_flags, parser_chain  # the same parser

    text = read_text(args.file, "FILE") if args.file == "-" else _read(Path(args.file))
    try:
        data = json.loads(text)
    except json.JSONDecodeError as err:
        raise SpecError(f"{args.file}: not JSON ({err.msg}, line {err.lineno})") from None
    if not isinstance(data, dict) or data.get("format") != "rolltrack/traces":
        raise SpecError(f"{args.file}: not a trace file of simulate --save or check --format json")
    words = data.get("command")
    if not isinstance(words, list) or not all(isinstance(w, str) for w in words) or not words:
        raise SpecError(f"{args.file}: names no command that built its model")
    if words[0] not in ("check", "simulate"):
        raise SpecError(f"{args.file}: its command is {words[0]!r}, not check or simulate")
    stored = data.get("config")
    if isinstance(stored, dict):  # the run's configuration: rebuilt without the parser
        from specs.registry import build
        from specs.run import RunConfig

        run = RunConfig.from_mapping(stored, where=f"{args.file}: config")
        model = run.model
        built = build(run.model, run.options, command=words[0])
    else:
        parser, _ = build_parser()
        try:
            original = parser.parse_args(words)
        except UsageError as err:
            raise SpecError(f"{args.file}: its command no longer parses ({err})") from None
        original.given_flags = given_flags(parser_chain(parser, original), words)
        built = build_model(original, words[0])
        model = original.spec.name
    props = {p.name: p for p in built.properties}
    traces = data.get("traces")
    if not isinstance(traces, dict):
        raise SpecError(f"{args.file}: holds no traces")
    mismatched = 0
    print(f"model {model}: {built.description} ({' '.join(words)})")
    for name, stored in traces.items():
        trace = replay(built.system, stored)
        prop = props.get(name)
        verdict = stored.get("verdict", "")
        if prop is None:
            again = "NOT reproduced: the model has no such property now"
        else:
            again = "reproduced" if _judged(built, prop, trace, verdict) else "NOT reproduced"
        mismatched += again.startswith("NOT")
        print(f"  {name}: {verdict} in {len(trace)} steps, replayed: {again}")
        if args.text:
            print(render_text(built.system, trace))
    return 1 if mismatched else 0


def _judged(built: Built, prop: Property, trace: Trace, verdict: str) -> bool:
    """Whether the replayed ``trace`` still shows ``verdict`` of ``prop`` on the model."""
    system = built.system
    holds = [prop(system.view(step.key)) for step in trace.steps]
    last = trace.steps[-1].key
    if verdict == "witnessed":  # a sometimes: the walk ends where it holds
        return holds[-1]
    if prop.kind is Kind.DEADLOCK:  # a stuck state that is not allowed to stop
        return not system.successors(last) and not holds[-1]
    if prop.kind.liveness:  # a lasso back to the loop's start (its last state is that state,
        if trace.loop_start is None:  # or steps to it): eventually never holds on it, and
            return False  # stabilises fails somewhere in the loop
        back = trace.steps[trace.loop_start].key
        closes = last == back or any(
            k == back for _, branches in system.successors(last) for _, k in branches
        )
        loop = holds[trace.loop_start :]
        return closes and (not any(holds) if prop.kind is Kind.EVENTUALLY else not all(loop))
    return not holds[-1]  # an always: the trace ends where it fails


def _read(path: Path) -> str:
    try:
        return path.read_text()
    except OSError as err:
        raise SpecError(f"{path}: {err.strerror or err}") from None
