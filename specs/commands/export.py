"""``rolltrack export STUDY``: a model behind an exact finding, written for PRISM, Storm, Graphviz.

    rolltrack export election -n 3 --ids 2 --format drn --out election.drn
    rolltrack export ringsize -n 3 --ids 2 --links unordered --format prism --out ringsize
    rolltrack export loop --numbers 3 --storm

``--format drn`` (Storm's explicit format, exact fractions; the default), ``prism`` (``.tra``,
``.sta``, ``.lab`` and one ``.<reward>.trew`` per reward model, beside ``--out``), ``dot``
or ``json``; without ``--out`` a single-file format goes to stdout. ``--storm`` asks Storm
(the optional ``stormpy``) every question the study states and prints its answer beside
ours; exit 1 if any differs. The studies are `specs.export`'s.
"""

from __future__ import annotations

import argparse
import sys
from fractions import Fraction
from pathlib import Path

from protocol.checker.export import ExportError, to_dot, to_drn, to_json, to_prism
from protocol.checker.storm import StormError
from protocol.commands.guard import cap, check_outputs
from specs.registry import MAX_STATES, SpecError, require_affordable

__all__ = ["INPUT_ERRORS", "register"]

INPUT_ERRORS: tuple[type[Exception], ...] = (ExportError, StormError)

FORMATS = ("drn", "prism", "dot", "json")


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "export",
        help="write a model behind an exact finding for PRISM, Storm or Graphviz",
        description="Write the explored Markov chain or MDP of a study, with labels for its "
        "targets and reward models for what it counts; --storm checks our numbers with Storm.",
    )
    studies = p.add_subparsers(dest="study", metavar="STUDY", parser_class=type(p))
    studies.required = True
    e = studies.add_parser("election", help="Itai-Rodeh election: rounds, P(within L rounds)")
    e.add_argument("--modules", "-n", type=int, required=True, metavar="N")
    e.add_argument("--ids", type=int, required=True, metavar="K", help="ids drawn from 1..K")
    e.add_argument("--links", choices=("fifo", "unordered"), default="fifo")
    e.add_argument("--within", type=int, default=3, metavar="L", help="P(elected within 1..L)")
    r = studies.add_parser("ringsize", help="Itai-Rodeh ring size: P(final estimate wrong)")
    r.add_argument("--modules", "-n", type=int, required=True, metavar="N")
    r.add_argument("--ids", type=int, required=True, metavar="K", help="ids drawn from 1..K")
    r.add_argument("--links", choices=("fifo", "unordered"), default="fifo")
    lp = studies.add_parser("loop", help="NOTALOOP on a chain of 3: a false loop, how soon")
    lp.add_argument("--reading", choices=("paper", "fixed"), default="paper")
    lp.add_argument("--numbers", type=int, default=2, metavar="R", help="random numbers 1..R")
    lp.add_argument("--extra", type=int, default=0, metavar="E", help="ticks added to T")
    rc = studies.add_parser("recovery", help="recovery under random loss: expected ticks")
    rc.add_argument("--modules", "-n", type=int, default=3, metavar="N")
    rc.add_argument("--steps", type=int, default=2, metavar="K")
    rc.add_argument("--delay", type=int, default=1, metavar="D")
    rc.add_argument("--loss", default="1/10", metavar="P", help="loss probability, e.g. 1/10")
    for child in (e, r, lp, rc):
        child.add_argument("--format", choices=FORMATS, default="drn")
        child.add_argument(
            "--out", type=Path, metavar="PATH", help="file (prism: the base name of its files)"
        )
        child.add_argument("--storm", action="store_true", help="check every number with Storm")
        child.add_argument(
            "--max-states",
            type=int,
            default=MAX_STATES,
            metavar="S",
            help=f"stop (exit 3) beyond S states (default {MAX_STATES:,})",
        )
        child.set_defaults(handler=_export)


def _loss(text: str) -> Fraction:
    try:
        loss = Fraction(text)
    except (ValueError, ZeroDivisionError):
        raise SpecError(
            f"--loss takes a probability such as 1/10 or 0.1, got {text[:40]!r}"
        ) from None
    if not 0 <= loss < 1:
        raise SpecError(f"--loss must be at least 0 and below 1, got {text[:40]}")
    return loss


def _study_arguments(args: argparse.Namespace) -> dict[str, object]:
    """The study's keyword arguments from the flags, each capped before any work."""
    cap("--max-states", args.max_states, low=1)
    if args.study in ("election", "ringsize"):
        cap("--modules", args.modules, low=2, high=6, why="the exact chains grow as ids^N")
        cap("--ids", args.ids, low=2, high=6, why="one id never elects; the fractions grow")
        require_affordable(args.modules, args.ids, args.max_states)
        kw: dict[str, object] = {"n": args.modules, "ids": args.ids, "links": args.links}
        if args.study == "election":
            cap("--within", args.within, low=1, high=20, why="one reward-bounded query a round")
            kw["within"] = args.within
        return kw
    if args.study == "loop":
        cap("--numbers", args.numbers, low=2, high=6, why="the chain of 3 grows with R")
        cap("--extra", args.extra, low=0, high=20, why="the model grows with T")
        return {"numbers": args.numbers, "extra": args.extra, "reading": args.reading}
    cap("--modules", args.modules, low=2, high=4, why="the lossy model grows fast with N")
    cap("--steps", args.steps, low=1, high=4, why="the lossy model grows with the steps")
    cap("--delay", args.delay, low=0, high=2, why="every message in flight carries its age")
    return {"n": args.modules, "steps": args.steps, "delay": args.delay, "loss": _loss(args.loss)}


def _outputs(args: argparse.Namespace) -> list[Path]:
    """The files a format writes (none: stdout), checked before the model is built."""
    out: Path | None = args.out
    if args.format == "prism":
        if out is None:
            raise SpecError("--format prism writes several files: give --out BASE")
        return [out.with_name(out.name + s) for s in (".tra", ".sta", ".lab")]
    return [] if out is None else [out]


def _export(args: argparse.Namespace) -> int:
    from specs.export import STUDIES, compare

    kwargs = _study_arguments(args)
    check_outputs(("--out", path) for path in _outputs(args))
    study = STUDIES[args.study](**kwargs, max_states=args.max_states)
    model = study.model
    if args.format == "prism":
        files = to_prism(model)
        for suffix, text in files.items():
            args.out.with_name(args.out.name + suffix).write_text(text)
        written = ", ".join(args.out.name + s for s in files)
    else:
        writer = {"drn": lambda m: to_drn(m, study.title), "dot": to_dot, "json": to_json}
        text = writer[args.format](model)
        if args.out is None:
            sys.stdout.write(text)
            written = "stdout"
        else:
            args.out.write_text(text)
            written = str(args.out)
    kind = "Markov chain" if model.is_dtmc else "MDP"
    say = sys.stderr if args.out is None and args.format != "prism" else sys.stdout
    print(
        f"{study.title}: {kind}, {model.states:,} states, {model.choices:,} choices, "
        f"{model.transitions:,} transitions -> {written}",
        file=say,
    )
    if not args.storm:
        return 0
    differ = 0
    for query, theirs, agrees in compare(study):
        differ += not agrees
        mark = "=" if agrees else "DIFFERS"
        print(f"{query.name}: ours {query.ours}, Storm {theirs}  {mark}", file=say)
    print(f"Storm agrees on {len(study.queries) - differ} of {len(study.queries)}", file=say)
    return 1 if differ else 0
