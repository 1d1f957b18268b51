"""``rolltrack analyze``: exact numbers from the Markov analysis of the explored models.

- ``analyze election --modules N [--ids K]``: expected rounds (fraction and decimal) and
  P(elected within L rounds) for L = 1..5, with the state counts;
- ``analyze ringsize --modules N --ids R``: the probability that the final estimate is wrong
  (``--sample RUNS``: estimated from seeded random runs, for rings too big to explore);
- ``analyze compose --modules N --ids R --quiet Q --delay D``: ring size with the quiet
  period, then election on the learned size: the probability it does not end well;
- ``analyze prism-sle --modules N --ids K``: the PRISM synchronous leader election case study
  rebuilt from our automata, next to the published value.

Tables for people, ``--format json`` for machines; exit 2 with one line on bad input.
"""

from __future__ import annotations

import argparse
import json
import sys
from fractions import Fraction
from typing import Any

from protocol.checker import Bounds
from protocol.checker.markov import MarkovError
from protocol.commands.guard import cap, require
from protocol.election import Rounds
from protocol.network import NetworkError, Order
from specs.config import MAX_DEADLINE, MAX_TICKS
from specs.registry import MAX_STATES, SpecError, require_affordable

__all__ = ["INPUT_ERRORS", "MAX_STATES", "register"]

INPUT_ERRORS: tuple[type[Exception], ...] = (SpecError, NetworkError, MarkovError)

MAX_EXACT_IDS = 16
"""Beyond this id range the exact solver's fractions grow too large to finish in minutes."""

_NEVER = (
    "with ids 1..1 every module draws the same id every round: no leader is ever elected "
    "(P = 0, expected rounds infinite)"
)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "analyze",
        help="exact probabilities and expected rounds of a protocol",
        description="Exact Markov analysis of an explored model (fractions, min and max over "
        "schedulers where the schedule matters).",
    )
    models = p.add_subparsers(dest="analysis", metavar="MODEL", parser_class=type(p))
    models.required = True
    e = models.add_parser("election", help="Itai-Rodeh election: expected rounds, P(within L)")
    _common(e, ids_help="ids drawn from 1..K (default N)")
    e.add_argument("--rounds", choices=[r.value for r in Rounds], default=Rounds.NUMBERS.value)
    e.set_defaults(handler=_election)
    r = models.add_parser("ringsize", help="Itai-Rodeh ring size: P(final estimate wrong)")
    _common(r, ids_help="ids drawn from 1..R", required=True)
    r.add_argument(
        "--sample",
        type=int,
        metavar="RUNS",
        help="estimate from RUNS seeded random runs (95%% interval) instead of exploring",
    )
    r.add_argument("--seed", type=int, default=0, help="seed of --sample (default 0)")
    r.set_defaults(handler=_ringsize)
    c = models.add_parser("compose", help="ring size (quiet period) then election")
    _common(c, ids_help="ring-size ids drawn from 1..R", required=True, links=False)
    c.add_argument("--quiet", type=int, required=True, metavar="Q", help="quiet ticks to decide")
    c.add_argument("--delay", type=int, required=True, metavar="D", help="delivery deadline")
    c.set_defaults(handler=_compose)
    s = models.add_parser("prism-sle", help="PRISM synchronous leader election, with our automata")
    _common(s, ids_help="ids drawn from 1..K", required=True, links=False)
    s.set_defaults(handler=_prism)
    from specs.recovery_analysis import register_analysis

    register_analysis(models)


def _common(
    p: argparse.ArgumentParser, *, ids_help: str, required: bool = False, links: bool = True
) -> None:
    p.add_argument("--modules", "-n", type=int, required=True, metavar="N")
    p.add_argument("--ids", type=int, required=required, metavar="K", help=ids_help)
    if links:
        p.add_argument("--links", choices=[o.value for o in Order], default=Order.FIFO.value)
    p.add_argument("--format", choices=("text", "json"), default="text")
    p.add_argument(
        "--max-states",
        type=int,
        default=MAX_STATES,
        metavar="S",
        help=f"stop (exit 3) beyond S states (default {MAX_STATES:,})",
    )
    p.add_argument(
        "--max-memory",
        type=float,
        metavar="MB",
        help="stop (exit 3) beyond MB of memory (default: 80%% of the machine's)",
    )


def _limits(args: argparse.Namespace) -> None:
    """Refuse budgets that allow nothing (they were clamped silently before)."""
    cap("--max-states", args.max_states, low=1)
    cap("--max-memory", args.max_memory, low=1)


def _number(x: Fraction | float) -> str:
    if isinstance(x, Fraction):
        return f"{x} = {float(x):.12g}"
    return f"{x:.12g} (floating point)"


def _pair(lo: Fraction | float, hi: Fraction | float) -> str:
    return _number(lo) if lo == hi else f"min {_number(lo)}, max {_number(hi)}"


def _emit(args: argparse.Namespace, data: dict[str, Any], lines: list[str]) -> int:
    if args.format == "json":
        json.dump(data, sys.stdout, indent=2)
        print()
    else:
        print("\n".join(lines))
    return 0


def _affordable(args: argparse.Namespace, ids: int | None) -> None:
    _limits(args)
    require_affordable(args.modules, args.modules if ids is None else ids, args.max_states)


def _exact_ids(ids: int | None) -> None:
    if ids == 1:
        raise SpecError(_NEVER)
    if ids is not None and ids > MAX_EXACT_IDS:
        raise SpecError(
            f"--ids {ids}: the exact analysis takes up to {MAX_EXACT_IDS} ids (its fractions grow "
            "too large beyond); the closed forms in docs/findings.md cover any range"
        )


def _election(args: argparse.Namespace) -> int:
    from specs.election_analysis import analyse_election

    if args.modules < 2 or (args.ids is not None and args.ids < 1):
        raise SpecError("needs --modules >= 2 and --ids >= 1")
    _exact_ids(args.ids)
    if Order(args.links) is Order.UNORDERED and Rounds(args.rounds) is Rounds.NONE:
        raise SpecError(
            "without round numbers on unordered links rounds drift apart without bound (the "
            "known-buggy variant): rolltrack check election --variant no-rounds-non-fifo"
        )
    _affordable(args, args.ids)
    a = analyse_election(
        args.modules,
        args.ids,
        rounds=Rounds(args.rounds),
        order=Order(args.links),
        max_states=args.max_states,
    )
    how = "one scheduler (deliveries commute)" if a.scheduled else "min and max over schedulers"
    lines = [
        f"Itai-Rodeh election, ring of {a.modules}, ids 1..{a.ids}, {a.order.value} links, "
        f"rounds {a.rounds.value}",
        f"states {a.states:,}  transitions {a.transitions:,}  symmetry order "
        f"{a.symmetry_order}  {how}  {a.explore_seconds + a.solve_seconds:.2f} s",
        f"expected rounds: {_pair(*a.expected_rounds)}",
        *(
            f"P(elected within {n} round{'s' if n > 1 else ''}): {_pair(lo, hi)}"
            for n, (lo, hi) in enumerate(a.within, start=1)
        ),
        "P(elected eventually) = 1 under every weakly fair scheduler: "
        + ("yes" if a.fair_probability_one else "NO"),
    ]
    return _emit(args, a.summary(), lines)


def _ringsize(args: argparse.Namespace) -> int:
    from specs.ringsize import ringsize_error

    require(args, "--seed", "--sample", "it seeds the random runs of --sample")
    if args.sample is not None:
        _limits(args)
        return _ringsize_sample(args)
    _affordable(args, args.ids)
    e = ringsize_error(args.modules, args.ids, order=Order(args.links), max_states=args.max_states)
    data = {
        "modules": e.modules,
        "ids": e.ids,
        "links": args.links,
        "states": e.states,
        "error": {"min": str(e.low), "max": str(e.high), "decimal": float(e.high)},
    }
    lines = [
        f"Itai-Rodeh ring size, ring of {e.modules}, ids 1..{e.ids}, {args.links} links",
        f"states {e.states:,}",
        f"P(final estimate wrong): {_pair(e.low, e.high)}",
    ]
    return _emit(args, data, lines)


def _ringsize_sample(args: argparse.Namespace) -> int:
    from specs.ringsize_sampling import sample_error

    if Order(args.links) is not Order.FIFO:
        raise SpecError(
            "--sample needs fifo links: only there does every scheduler give the same error"
        )
    e = sample_error(args.modules, args.ids, runs=args.sample, seed=args.seed)
    lo, hi = e.interval
    data = {
        "modules": e.modules,
        "ids": e.ids,
        "links": args.links,
        "runs": e.runs,
        "seed": e.seed,
        "wrong": e.wrong,
        "error": {"estimate": e.estimate, "low95": lo, "high95": hi},
        "mean_steps": e.mean_steps,
        "seconds": e.seconds,
    }
    lines = [
        f"Itai-Rodeh ring size, ring of {e.modules}, ids 1..{e.ids}, fifo links, "
        f"{e.runs:,} random runs (seed {e.seed}), {e.mean_steps:.0f} steps each on average, "
        f"{e.seconds:.1f} s",
        f"wrong final estimate in {e.wrong:,} runs: P = {e.estimate:.4f}, "
        f"95% interval [{lo:.4f}, {hi:.4f}] (Wilson)",
    ]
    return _emit(args, data, lines)


def _compose(args: argparse.Namespace) -> int:
    from specs.ringsize import composed_error

    _affordable(args, args.ids)
    if args.quiet < 1 or args.delay < 0:
        raise SpecError("needs --quiet >= 1 and --delay >= 0")
    cap("--quiet", args.quiet, high=MAX_TICKS, why="a counter each module keeps")
    cap("--delay", args.delay, high=MAX_DEADLINE, why="a message in flight carries its age")
    lo, hi, states = composed_error(
        args.modules,
        args.ids,
        quiet=args.quiet,
        deadline=args.delay,
        bounds=Bounds(max_states=args.max_states),
    )
    data = {
        "modules": args.modules,
        "ids": args.ids,
        "quiet": args.quiet,
        "delay": args.delay,
        "states": states,
        "error": {"min": str(lo), "max": str(hi), "decimal": float(hi)},
    }
    lines = [
        f"ring size (ids 1..{args.ids}, decide after {args.quiet} quiet ticks, delivery within "
        f"{args.delay}) then election, ring of {args.modules}",
        f"states {states:,}",
        f"P(not one leader with every other module passive): {_pair(lo, hi)}",
    ]
    return _emit(args, data, lines)


def _prism(args: argparse.Namespace) -> int:
    from specs.prism_sle import PUBLISHED, analyse_sync, expected_rounds_closed_form

    if args.modules < 2 or args.ids < 1:
        raise SpecError("needs --modules >= 2 and --ids >= 1")
    _exact_ids(args.ids)
    _affordable(args, args.ids)
    a = analyse_sync(args.modules, args.ids, max_states=args.max_states)
    published = PUBLISHED.get((a.modules, a.ids))
    by_hand = expected_rounds_closed_form(a.modules, a.ids)
    data = {
        "modules": a.modules,
        "ids": a.ids,
        "states": a.states,
        "expected_rounds": str(a.expected_rounds),
        "published": None if published is None else str(published),
        "closed_form": str(by_hand),
        "elected_within": [str(x) for x in a.within],
    }
    lines = [
        f"PRISM synchronous leader election, N={a.modules}, K={a.ids} (our automata)",
        f"states {a.states:,}",
        f"expected rounds: {_number(a.expected_rounds)}",
        f"published (Storm exact, QVBS): {'not published' if published is None else published}",
        f"closed form 1/P(some id unique): {by_hand}",
        *(f"P(elected within {n}): {_number(x)}" for n, x in enumerate(a.within, start=1)),
    ]
    return _emit(args, data, lines)
