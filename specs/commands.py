"""``rolltrack check MODEL``: exhaustive checking of a registered model, from the command line.

Progress goes to stderr, a summary table (or ``--format json``) to stdout. The shortest trace
of each violated property is printed as numbered text, and ``--trace out.svg`` writes the
first one as a message sequence chart. Exit code 1 when a property is violated, 2 on bad input,
3 when a limit (``--max-states``, ``--max-seconds``, ``--max-memory``) stopped the search with
properties undecided, 130 on Ctrl-C (after the partial table).

Every model honours every common flag or refuses it: ``--modules`` within the model's range
(`specs.registry.ModelSpec`), and a typed ``--modules``, ``--topology``, ``--network`` or
``--delay`` that the built model does not use is refused (the model is compared with what was
asked), so no flag is silently ignored.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

from protocol.checker import Bounds, ReductionError, Result, SymmetryError, check, render_text
from protocol.checker.msc import write_msc
from protocol.commands.guard import cap, check_outputs, given, read_text
from protocol.guard import Interrupted
from protocol.network import Network, NetworkError
from protocol.plan import PlanError
from protocol.topology import Topology, TopologyError
from specs.registry import Built, ModelSpec, SpecError, models

__all__ = [
    "INPUT_ERRORS",
    "MAX_DEADLINE",
    "MAX_TICKS",
    "build_model",
    "network_from",
    "register",
    "topology_from",
]

INPUT_ERRORS: tuple[type[Exception], ...] = (
    SpecError,
    NetworkError,
    TopologyError,
    SymmetryError,
    PlanError,
    ReductionError,
)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "check",
        help="exhaustively check a registered model",
        description="Exhaustively check a model: every schedule, every outcome.",
    )
    models_sub = p.add_subparsers(dest="model", metavar="MODEL", parser_class=type(p))
    models_sub.required = True
    for spec in models().values():
        m = models_sub.add_parser(spec.name, help=spec.summary, description=spec.summary)
        _common(m, spec)
        spec.arguments(m)
        m.set_defaults(handler=_check, spec=spec)


def _common(p: argparse.ArgumentParser, spec: ModelSpec) -> None:
    p.add_argument(
        "--modules",
        "-n",
        type=int,
        metavar="N",
        help=f"ring or chain size (default {spec.default_modules}; with --topology, its size)",
    )
    p.add_argument("--topology", metavar="TEXT", help='a topology such as "0.B-1.F 1.B-2.F"')
    p.add_argument("--delay", type=int, metavar="D", help="discrete time with delivery deadline D")
    p.add_argument(
        "--network",
        default="fifo",
        metavar="SPEC",
        help="fifo | unordered, plus lossy, dup, drop-on-full, capacity=K, deadline=D",
    )
    if spec.variants:
        p.add_argument(
            "--variant", choices=spec.variants, help="a known-buggy variant to run instead"
        )
    p.add_argument("--symmetry", action="store_true", help="reduce by the topology's automorphisms")
    p.add_argument(
        "--reduction",
        choices=("none", "por"),
        default="none",
        help="por: partial-order reduction (safety only: refused with liveness properties)",
    )
    p.add_argument(
        "--safety-only",
        action="store_true",
        help="check only the always, sometimes and deadlock properties",
    )
    p.add_argument("--max-states", type=int, metavar="K")
    p.add_argument("--max-seconds", type=float, metavar="S")
    p.add_argument(
        "--max-memory",
        type=float,
        metavar="MB",
        help="stop with a partial report beyond MB of memory (default: 80%% of the machine's)",
    )
    p.add_argument(
        "--trace", type=Path, metavar="OUT.svg", help="write the first violation as a chart"
    )
    p.add_argument("--format", choices=("text", "json"), default="text")


def network_from(args: argparse.Namespace, default: Network | None = None) -> Network:
    """The network of ``--network`` (over ``default``) with ``--delay`` as its deadline."""
    net = Network.parse(args.network) if args.network != "fifo" or default is None else default
    if net.deadline is not None and net.deadline > MAX_DEADLINE:
        raise NetworkError(_too_late("--network deadline", net.deadline))
    if getattr(args, "delay", None) is not None:
        if args.delay < 0:
            raise NetworkError(f"--delay must be at least 0, got {args.delay}")
        if args.delay > MAX_DEADLINE:
            raise NetworkError(_too_late("--delay", args.delay))
        if args.network != "fifo" and net.deadline not in (None, args.delay):
            raise NetworkError(
                f"--delay {args.delay} and --network deadline={net.deadline} disagree"
            )
        net = replace(net, deadline=args.delay)
    return net


MAX_DEADLINE = 64
"""The largest delivery deadline D: a message in flight carries its age, 0..D."""

MAX_TICKS = 10_000
"""The largest timer a model takes (periods, timeouts, windows), in ticks."""


def _too_late(flag: str, value: int) -> str:
    return (
        f"{flag} must be at most {MAX_DEADLINE} (a message in flight carries its age, and the "
        f"findings need D <= 3), got {value:,}"
    )


def topology_from(args: argparse.Namespace, default: Topology) -> Topology:
    """``--topology`` when given (its size must agree with an explicit ``--modules``), else
    ``default``."""
    text = getattr(args, "topology", None)
    if text is None:
        return default
    if not text.strip():
        raise SpecError("--topology is empty")
    topology = (
        Topology.from_json(text)
        if text.lstrip().startswith("{")
        else Topology.parse(text, multi=True)
    )
    spec = getattr(args, "spec", None)
    if spec is not None:
        cap("--topology size", topology.modules, high=spec.max_modules, why=spec.too_big)
    stated = getattr(args, "modules_given", None)
    if stated is not None and stated != topology.modules:
        raise SpecError(
            f"--modules {stated} but --topology has {topology.modules} modules "
            f"(prefix it with n={stated} to add unlinked ones)"
        )
    return topology


INCOMPLETE = 3
"""Exit code when a limit stopped the search before every property was decided."""

INTERRUPTED = 130
"""Exit code on Ctrl-C (after the partial table)."""


def _validate(args: argparse.Namespace) -> None:
    spec: ModelSpec = args.spec
    args.modules_given = args.modules
    if args.modules is None:
        args.modules = spec.default_modules
    cap("--modules", args.modules, low=spec.min_modules, high=spec.max_modules, why=spec.too_big)
    if args.max_states is not None and args.max_states < 1:
        raise SpecError(f"--max-states must be at least 1, got {args.max_states}")
    if args.max_seconds is not None and not args.max_seconds > 0:
        raise SpecError(f"--max-seconds must be positive, got {args.max_seconds}")
    cap("--max-memory", args.max_memory, low=1)
    check_outputs([("--trace", args.trace)])
    if args.topology is not None:
        args.topology = read_text(args.topology, "--topology")
    network_from(args)  # validate --network and --delay even for models that fix their own


def _honoured(args: argparse.Namespace, built: Built, name: str) -> None:
    """Refuse a typed --modules, --topology, --network or --delay the built model ignores."""
    system = built.system
    if given(args, "--modules") and system.n != args.modules:
        raise SpecError(f"{name} runs {system.n} modules: it takes no --modules {args.modules}")
    if given(args, "--topology") and system.topology != topology_from(args, system.topology):
        raise SpecError(f"{name} runs on {system.topology}: it takes no --topology")
    asked: dict[str, Any] = {}
    if given(args, "--network"):
        parsed, default = Network.parse(args.network), Network()
        asked = {f: getattr(parsed, f) for f in default.__dataclass_fields__}
        asked = {f: v for f, v in asked.items() if v != getattr(default, f)}
    if given(args, "--delay"):
        asked["deadline"] = args.delay
    for field_name, value in asked.items():
        if getattr(system.network, field_name) != value:
            flag = "--delay" if field_name == "deadline" and given(args, "--delay") else "--network"
            raise SpecError(
                f"{name} fixes its own links ({_describe(system.network)}): it does not take "
                f"{flag} {args.delay if flag == '--delay' else args.network}"
            )


def _describe(net: Network) -> str:
    words = [net.order.value] + [
        w for w, on in (("lossy", net.lossy), ("dup", net.duplicating)) if on
    ]
    if net.capacity is not None:
        words.append(f"capacity={net.capacity}")
    if net.deadline is not None:
        words.append(f"deadline={net.deadline}")
    return ",".join(words)


def build_model(args: argparse.Namespace, name: str | None = None) -> Built:
    """The model of a ``check``/``simulate`` command line: flags validated, the model built,
    and every typed flag it ignores refused (``name`` words the refusals)."""
    _validate(args)
    built: Built = args.spec.build(args)
    _honoured(args, built, name or f"check {args.spec.name}")
    return built


def _check(args: argparse.Namespace) -> int:
    built = build_model(args)
    if args.safety_only:
        built.properties = [p for p in built.properties if not p.kind.liveness]
    try:
        result = check(
            built.system,
            built.properties,
            symmetry=args.symmetry,
            reduction=args.reduction,
            bounds=Bounds(
                max_states=args.max_states,
                max_seconds=args.max_seconds,
                max_memory_mb=args.max_memory,
            ),
        )
    except Interrupted as stop:
        print(_table(args, built, stop.partial))
        print(f"interrupted: the table above is partial, exit {INTERRUPTED}", file=sys.stderr)
        return INTERRUPTED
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
    if args.trace is not None and first is not None and first.trace is not None:
        try:
            write_msc(
                built.system,
                first.trace,
                args.trace,
                title=f"{args.spec.name}: {first.name}",
            )
        except OSError as err:
            raise SpecError(f"--trace {args.trace}: {err.strerror or err}") from None
        print(f"\nchart written to {args.trace}", file=sys.stderr)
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
        "description": built.description,
        **r.summary(),
    }
    out["traces"] = {  # structured and replayable: rolltrack replay FILE
        d.name: {"verdict": d.status, "kind": d.kind.value, **trace_json(built.system, d.trace)}
        for d in r.discoveries.values()
        if d.trace is not None and d.status == "violated"
    }
    return out
