"""``rolltrack topologies`` (enumerate or count configurations) and ``rolltrack topology show``.

``--check NAME`` runs a check on each configuration listed and ends with a summary line. The
checks live in ``specs`` (which ``protocol`` never imports): the ``rolltrack`` command hands
them in explicitly, as the ``checkers`` default of this parser (`use_checkers`).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any, TextIO

from protocol.commands.guard import cap, read_text, refuse_together, require
from protocol.enumerate import configurations, count_configurations
from protocol.groundtruth import GroundTruth, ground_truth
from protocol.guard import checkpoint
from protocol.topology import Topology, TopologyError, parse_ports

__all__ = [
    "INPUT_ERRORS",
    "MAX_MODULES",
    "CheckError",
    "Checker",
    "Verdict",
    "register",
    "use_checkers",
]


class CheckError(ValueError):
    """An unknown ``--check`` name or a malformed ``--param``."""


INPUT_ERRORS: tuple[type[Exception], ...] = (TopologyError, CheckError)

MAX_MODULES: dict[int, tuple[int, str]] = {
    1: (200, "with 1-2 ports every class is a chain or a ring: 200 modules count in ~20 s"),
    3: (10, "with 3 ports every connected graph is visited: 10 modules take ~20 s, 11 minutes"),
    4: (8, "with 4-6 ports every connected graph is visited: 9 modules take minutes to hours"),
}
"""The largest ``--modules`` by the number of ports allowed (the entry at or below it)."""


@dataclass(frozen=True)
class Verdict:
    """What a check concluded about one configuration, against its ground truth."""

    correct: bool
    text: str
    violations: tuple[str, ...] = ()
    states: int = 0


Checker = Callable[[Topology, Mapping[str, str], int | None], Verdict]
"""A check for ``--check NAME``: it gets a configuration, the ``--param KEY=VALUE`` options
as a dict of text, and ``--delay`` (None when not given)."""


def use_checkers(sub: argparse._SubParsersAction[Any], checkers: Mapping[str, Checker]) -> None:
    """Give ``rolltrack topologies --check`` its checks (the parser `register` added)."""
    sub.choices["topologies"].set_defaults(checkers=dict(checkers))


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "topologies",
        help="list or count non-isomorphic connected configurations",
        description="List (streamed) or count non-isomorphic connected port graphs of N modules.",
    )
    p.add_argument("--modules", "-n", type=int, required=True, metavar="N")
    p.add_argument(
        "--ports", default="F,B,L,R,U,D", help="port subset, e.g. F,B (default: all six)"
    )
    p.add_argument(
        "--loops-only", action="store_true", help="only configurations with a rolling-track loop"
    )
    p.add_argument("--trees", action="store_true", help="only configurations whose graph is a tree")
    p.add_argument(
        "--count", action="store_true", help="print the number of classes (Burnside) instead"
    )
    p.add_argument("--format", choices=("text", "json", "jsonl"), default="text")
    p.add_argument("--limit", type=int, metavar="K", help="stop after K configurations")
    p.add_argument("--check", metavar="NAME", help="run a registered check on each (e.g. loop)")
    p.add_argument("--delay", type=int, metavar="D", help="delivery deadline for --check")
    p.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a parameter of the check (repeatable), e.g. timeout=7",
    )
    p.set_defaults(handler=_topologies)

    show = sub.add_parser("topology", help="inspect one configuration")
    show_sub = show.add_subparsers(dest="action", metavar="ACTION", parser_class=type(p))
    show_sub.required = True
    s = show_sub.add_parser("show", help="ground truth of one configuration")
    s.add_argument(
        "topology",
        metavar="TEXT",
        help='e.g. "0.B-1.F 1.B-2.F 2.B-0.F", its JSON form, or - to read it from stdin',
    )
    s.add_argument("--multi", action="store_true", help="allow several links between two modules")
    s.add_argument("--format", choices=("text", "json"), default="text")
    s.set_defaults(handler=_show)


def parse_topology_arg(text: str, *, multi: bool = False) -> Topology:
    """A topology from a CLI argument: the text form, or the JSON form when it starts with ``{``."""
    if text.lstrip().startswith("{"):
        return Topology.from_json(text)
    return Topology.parse(text, multi=multi)


def _max_modules(ports: int) -> tuple[int, str]:
    return MAX_MODULES[max(k for k in MAX_MODULES if k <= max(ports, 1))]


def _refuse_conflicts(args: argparse.Namespace) -> None:
    why = "--count prints one number by Burnside's lemma, without listing"
    for flag in ("--limit", "--check"):
        refuse_together(args, "--count", flag, why)
    for flag in ("--delay", "--param"):
        require(args, flag, "--check", "it is a setting of the check run on each configuration")


def _topologies(args: argparse.Namespace) -> int:
    ports = parse_ports(args.ports)
    high, why = _max_modules(len(ports))
    if args.modules < 1:
        raise TopologyError(f"--modules must be at least 1, got {args.modules}")
    cap("--modules", args.modules, high=high, why=why)
    if args.limit is not None and args.limit < 0:
        raise TopologyError(f"--limit must be non-negative, got {args.limit}")
    _refuse_conflicts(args)
    filters = {"trees": args.trees, "loops_only": args.loops_only}
    if args.count:
        count = count_configurations(args.modules, ports, **filters)
        if args.format == "text":
            print(count)
        else:
            print(
                json.dumps(
                    {
                        "modules": args.modules,
                        "ports": ",".join(p.short for p in ports),
                        **filters,
                        "count": count,
                    }
                )
            )
        return 0
    # Streamed as found: progress counts what is listed (counting first would delay the first
    # line by as long as counting takes).
    stream: Iterator[Topology] = configurations(args.modules, ports, **filters)
    if args.check is not None:
        return _write_checked(sys.stdout, _limited(stream, args.limit), args)
    _write(sys.stdout, _limited(stream, args.limit), args.format)
    return 0


def _limited(stream: Iterator[Topology], limit: int | None) -> Iterator[Topology]:
    for i, topology in enumerate(stream):
        if limit is not None and i >= limit:
            return
        checkpoint(i + 1, limit, unit="configurations")
        yield topology


def _write(out: TextIO, stream: Iterator[Topology], fmt: str) -> None:
    """Stream configurations as text lines, one JSON array, or JSON lines; nothing is kept."""
    if fmt == "json":
        out.write("[")
        for i, topology in enumerate(stream):
            out.write(("," if i else "") + "\n " + json.dumps(_record(topology)))
        out.write("\n]\n")
        return
    for topology in stream:
        out.write((json.dumps(_record(topology)) if fmt == "jsonl" else str(topology)) + "\n")


def _record(topology: Topology) -> dict[str, Any]:
    return {"text": str(topology), **topology.to_json()}


def _checker(args: argparse.Namespace) -> Checker:
    checkers: Mapping[str, Checker] = getattr(args, "checkers", {})
    found = checkers.get(args.check)
    if found is None:
        have = ", ".join(sorted(checkers)) or "none registered"
        raise CheckError(f"unknown check {args.check!r} (have: {have})")
    params: dict[str, str] = {}
    for item in args.param:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise CheckError(f"malformed --param {item!r}: expected KEY=VALUE")
        params[key.strip()] = value.strip()
    args.params = params
    return found


def _write_checked(out: TextIO, stream: Iterator[Topology], args: argparse.Namespace) -> int:
    """Stream each configuration with its verdict, then a summary line; 1 on any violation."""
    run = _checker(args)
    checked = correct = violations = 0
    for i, topology in enumerate(stream):
        verdict = run(topology, args.params, getattr(args, "delay", None))
        checked += 1
        correct += verdict.correct
        violations += bool(verdict.violations)
        if args.format == "text":
            mark = "correct" if verdict.correct else "WRONG"
            broken = f"  violated: {', '.join(verdict.violations)}" if verdict.violations else ""
            out.write(f"{topology}  {verdict.text}  {mark}  {verdict.states} states{broken}\n")
        else:
            record = {**_record(topology), "check": {"name": args.check, **verdict.__dict__}}
            sep = ("," if i else "[") + "\n " if args.format == "json" else ""
            out.write(sep + json.dumps(record) + ("" if args.format == "json" else "\n"))
        out.flush()
    if args.format == "json":
        out.write("\n]\n" if checked else "[]\n")
    summary = (
        f"configurations checked {checked}, verdicts correct {correct}, violations {violations}"
    )
    print(summary, file=out if args.format == "text" else sys.stderr)
    return 1 if violations or correct < checked else 0


def _show(args: argparse.Namespace) -> int:
    text = read_text(args.topology, "TEXT")
    truth = ground_truth(parse_topology_arg(text, multi=args.multi))
    if args.format == "json":
        print(json.dumps(truth.to_json(), indent=2))
    else:
        print(render_truth(truth))
    return 0


def render_truth(truth: GroundTruth) -> str:
    """The ground truth of one topology as a table for people."""
    t = truth.topology
    rows = [("module", "type", "side ports", "in loop", "loop size")]
    for m in range(t.modules):
        size = next((lp.size for lp in truth.rolling_loops if m in lp.modules), None)
        sides = "".join(p.short for p in sorted(truth.side_ports[m])) or "-"
        rows.append(
            (
                str(m),
                str(truth.connection_types[m]),
                sides,
                "yes" if truth.in_loop[m] else "no",
                str(size or "-"),
            )
        )
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = [f"topology: {t}"]
    lines += [
        "  ".join(cell.ljust(w) for cell, w in zip(r, widths, strict=True)).rstrip() for r in rows
    ]

    def loops(found: tuple[Any, ...]) -> str:
        return (
            ", ".join("[" + " ".join(map(str, lp.modules)) + f"] size {lp.size}" for lp in found)
            or "none"
        )

    comps = ", ".join(f"{c.kind} [{' '.join(map(str, c.modules))}]" for c in truth.components)
    lines += [
        f"FRONT/BACK components: {comps}",
        f"rolling-track loops: {loops(truth.rolling_loops)}",
    ]
    lines.append(f"mis-oriented loops: {loops(truth.misoriented_loops)}")
    return "\n".join(lines)
