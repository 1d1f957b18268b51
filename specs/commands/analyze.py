"""``rolltrack analyze``: exact numbers from the Markov analysis of the explored models.

- ``analyze election --modules N [--ids K]``: expected rounds (fraction and decimal) and
  P(elected within L rounds) for L = 1..5, with the state counts;
- ``analyze ringsize --modules N --ids R``: the probability that the final estimate is wrong
  (``--sample RUNS``: estimated from seeded random runs, for rings too big to explore);
- ``analyze compose --modules N --ids R --quiet Q --delay D``: ring size with the quiet
  period, then election on the learned size: the probability it does not end well;
- ``analyze prism-sle --modules N --ids K``: the PRISM synchronous leader election case study
  rebuilt from our automata, next to the published value;
- ``analyze recovery --modules N``: worst-case and expected ticks of hop-counted recovery;
- ``analyze ac-loss [--loss 0,1/10] [--window W] [--confirm K] [--storm] [--plot FILE]``:
  AC on a lossy link: P(one decision flips), the expected ticks to a false open and the false
  flips per link per 1,000 hours, the ticks to read a break; Markov engine next to the closed
  form (and Storm), one row per loss; exit 1 when Storm differs.

Each study's flags are generated from its configuration (`specs.analysis_config`) and run by
`specs.analyses.analyse`, so a script gets the same numbers and the same refusals.
``--config FILE`` reads the configuration from a file (flags typed beside it win),
``--save-config FILE`` writes it, and every ``--format json`` result records it under
``config`` (``analysis`` and the fields: a file ``--config`` reads back).

Tables for people, ``--format json`` for machines; exit 2 with one line on bad input, 3 when
``--max-states`` or ``--max-memory`` stopped the exploration.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from typing import TYPE_CHECKING, Any, cast

from protocol.checker.markov import MarkovError
from protocol.commands.guard import check_outputs
from protocol.commands.options import config_from, save_config
from protocol.config import Config, ConfigError, option
from protocol.network import NetworkError
from specs.analysis_config import (
    ANALYSES,
    AcLossAnalysisConfig,
    AnalysisConfig,
    ComposeAnalysisConfig,
    ElectionAnalysisConfig,
    PrismSleConfig,
    RecoveryAnalysisConfig,
    RingSizeAnalysisConfig,
)
from specs.commands.studies import add_study, study_config
from specs.registry import MAX_STATES, SpecError

if TYPE_CHECKING:
    from specs.ac_loss import AcLossAnalysis
    from specs.election_analysis import ElectionAnalysis
    from specs.prism_sle import SyncAnalysis
    from specs.recovery_analysis import RecoveryAnalysis
    from specs.ringsize import ComposedError, ErrorProbability
    from specs.ringsize_sampling import ErrorSample

__all__ = ["INPUT_ERRORS", "MAX_STATES", "Output", "register"]

INPUT_ERRORS: tuple[type[Exception], ...] = (SpecError, NetworkError, MarkovError, ConfigError)


@dataclass(frozen=True, kw_only=True)
class Output(Config):
    """How ``analyze`` prints its result (not part of the study's configuration)."""

    format: str = option(
        "text", "a table for people, or JSON for machines", choices=("text", "json")
    )


Lines = tuple[dict[str, Any], list[str]]
"""A result as JSON data and as the lines of its table."""

_HELP = {
    "election": "Itai-Rodeh election: expected rounds, P(within L)",
    "ringsize": "Itai-Rodeh ring size: P(final estimate wrong)",
    "compose": "ring size (quiet period) then election",
    "prism-sle": "PRISM synchronous leader election, with our automata",
    "recovery": "hop-counted recovery: worst-case and expected ticks to the end",
    "ac-loss": "AC on a lossy link: false flips, time to read a break",
}

_DESCRIPTION = {
    "recovery": "How long recovery takes: the worst case over every schedule (ticks, and "
    "seconds at a given tick length), and the expected ticks when each message is lost "
    "with probability --loss (the fixed reading retransmits; the paper's cannot).",
    "ac-loss": "Connection sensing on one docked link whose probes are each lost with "
    "probability --loss: the probability one decision flips a present link to missing, the "
    "expected ticks to such a false open and the false flips per link per 1,000 hours, and "
    "the ticks to read a real break (Markov engine, closed form, the checker's worst case; "
    "--storm asks Storm too). Defaults: the lossy profile (W = 12·P + D, k = 2).",
}


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "analyze",
        help="exact probabilities and expected rounds of a protocol",
        description="Exact Markov analysis of an explored model (fractions, min and max over "
        "schedulers where the schedule matters).",
    )
    studies = p.add_subparsers(dest="analysis", metavar="MODEL", parser_class=type(p))
    studies.required = True
    for name, cls in ANALYSES.configs.items():
        s = studies.add_parser(name, help=_HELP[name], description=_DESCRIPTION.get(name))
        add_study(s, cls, Output)
        s.set_defaults(handler=_analyze)


def _analyze(args: argparse.Namespace) -> int:
    from specs.analyses import analyse

    config = cast("AnalysisConfig", study_config(ANALYSES, args.analysis, args))
    output = config_from(Output, args)
    save = getattr(args, "save_config", None)
    check_outputs([("--save-config", save), ("--plot", getattr(config, "plot", None))])
    result = analyse(config)
    data, lines = _RENDER[args.analysis](config, result)
    record = ANALYSES.record(config)
    save_config(save, record)
    if output.format == "json":
        json.dump({**data, "config": record}, sys.stdout, indent=2)
        print()
    else:
        print("\n".join(lines))
    return 0 if getattr(result, "agrees", True) else 1


def _number(x: Fraction | float) -> str:
    if isinstance(x, Fraction):
        return f"{x} = {float(x):.12g}"
    return f"{x:.12g} (floating point)"


def _pair(lo: Fraction | float, hi: Fraction | float) -> str:
    return _number(lo) if lo == hi else f"min {_number(lo)}, max {_number(hi)}"


def _election(config: ElectionAnalysisConfig, a: ElectionAnalysis) -> Lines:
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
    return a.summary(), lines


def _ringsize(config: RingSizeAnalysisConfig, e: ErrorProbability | ErrorSample) -> Lines:
    from specs.ringsize_sampling import ErrorSample

    if isinstance(e, ErrorSample):
        return _ringsize_sample(config, e)
    data = {
        "modules": e.modules,
        "ids": e.ids,
        "links": config.links,
        "states": e.states,
        "error": {"min": str(e.low), "max": str(e.high), "decimal": float(e.high)},
    }
    lines = [
        f"Itai-Rodeh ring size, ring of {e.modules}, ids 1..{e.ids}, {config.links} links",
        f"states {e.states:,}",
        f"P(final estimate wrong): {_pair(e.low, e.high)}",
    ]
    return data, lines


def _ringsize_sample(config: RingSizeAnalysisConfig, e: ErrorSample) -> Lines:
    lo, hi = e.interval
    data = {
        "modules": e.modules,
        "ids": e.ids,
        "links": config.links,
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
    return data, lines


def _compose(config: ComposeAnalysisConfig, c: ComposedError) -> Lines:
    data = {
        "modules": config.modules,
        "ids": config.ids,
        "quiet": config.quiet,
        "delay": config.delay,
        "states": c.states,
        "error": {"min": str(c.low), "max": str(c.high), "decimal": float(c.high)},
    }
    lines = [
        f"ring size (ids 1..{config.ids}, decide after {config.quiet} quiet ticks, delivery "
        f"within {config.delay}) then election, ring of {config.modules}",
        f"states {c.states:,}",
        f"P(not one leader with every other module passive): {_pair(c.low, c.high)}",
    ]
    return data, lines


def _prism(config: PrismSleConfig, a: SyncAnalysis) -> Lines:
    from specs.prism_sle import PUBLISHED, expected_rounds_closed_form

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
    return data, lines


def _recovery(config: RecoveryAnalysisConfig, r: RecoveryAnalysis) -> Lines:
    n, advance, bound = config.modules, r.advance, r.worst.bound
    data: dict[str, Any] = {
        "modules": n,
        "reading": config.reading,
        "advance": advance.value,
        "worst_ticks": bound,
        "formula": r.formula,
        "worst_seconds": None if bound is None else bound * config.tick,
    }
    lines = [
        f"recovery of {n} modules, {config.reading} reading, {advance.value}, {config.steps} "
        f"steps, D = {config.delay}",
        f"worst case: {bound} ticks ({data['worst_seconds']:.2f} s at "
        f"{config.tick:.4g} s a tick); closed form {r.formula}",
    ]
    timed, loss = r.timed, config.loss
    if timed is not None:
        data |= {
            "loss": str(loss),
            "completes": str(timed.completes),
            "expected_ticks_max": None if timed.worst is None else float(timed.worst),
            "expected_ticks_min": None if timed.best is None else float(timed.best),
        }
        if timed.worst is None:
            lines.append(
                f"loss {loss}: recovery ends with probability {float(timed.completes):.6g} "
                "(no retransmission: every message must arrive)"
            )
        else:
            assert timed.best is not None
            lines.append(
                f"loss {loss}: expected {float(timed.best):.2f} to {float(timed.worst):.2f} "
                f"ticks (fastest and slowest scheduler), {timed.states:,} states"
            )
    return data, lines


def _decimal(x: Fraction | float | None) -> str:
    if x is None:
        return "-"
    if isinstance(x, float) and x == float("inf"):
        return "never"
    return f"{float(x):.6g}"


def _ac_loss(config: AcLossAnalysisConfig, a: AcLossAnalysis) -> Lines:
    one = config.delay == 0
    how = "every hop the same time" if one else f"hops of 0..{config.delay} ticks (min-max)"
    head = (
        f"AC on a lossy link: P = {config.period}, W = {config.ac_window}, k = "
        f"{config.confirm}, {how}; a tick {config.tick * 1000:.4g} ms"
    )
    lines = [
        head,
        "loss    P(flip)            E[T] ticks (closed form)        flips/link/1000h  "
        "E[R] ticks  break ticks  states",
    ]
    rows = []
    for n, c in zip(a.rows, a.closed, strict=True):
        flip = _decimal(n.flips[0]) if one else f"{_decimal(n.flips[0])}-{_decimal(n.flips[1])}"
        ticks = (
            _decimal(n.open_ticks[0])
            if one
            else f"{_decimal(n.open_ticks[0])}-{_decimal(n.open_ticks[1])}"
        )
        lines.append(
            f"{float(n.loss):<7.2%} {flip:<18} {ticks + ' (' + _decimal(c.open_ticks) + ')':<31} "
            f"{n.per_1000_hours:<17.4g} {_decimal(n.reconnect_ticks[0]):<11} "
            f"{_decimal(n.detect_ticks):<12} {n.states:,}"
        )
        rows.append(
            {
                "loss": str(n.loss),
                "flip": [str(x) for x in n.flips],
                "open_ticks": [str(x) for x in n.open_ticks],
                "reconnect_ticks": [str(x) for x in n.reconnect_ticks],
                "flips_per_link_per_1000_hours": n.per_1000_hours,
                "false_close": str(n.false_close),
                "misread": str(n.misread),
                "detect_ticks": None if n.detect_ticks is None else str(n.detect_ticks),
                "states": n.states,
                "closed_form": {
                    "run": c.run,
                    "flip": [str(x) for x in c.flips],
                    "open_ticks": None if c.open_ticks is None else str(c.open_ticks),
                    "detect_ticks": c.detect_ticks,
                },
            }
        )
    worst = a.worst_detection
    seconds = None if worst is None else worst * config.tick
    lines.append(
        f"a real break is read within {worst} ticks ({seconds:.3g} s) whatever is lost "
        "(checker, every loss pattern and schedule); a false close and a wrong type (neither "
        "the true one nor none): probability "
        + ("0" if all(n.false_close == 0 and n.misread == 0 for n in a.rows) else "NOT 0")
        if seconds is not None
        else "a real break may never be read (checker)"
    )
    data: dict[str, Any] = {
        "period": config.period,
        "window": config.ac_window,
        "confirm": config.confirm,
        "delay": config.delay,
        "tick": config.tick,
        "worst_detection_ticks": worst,
        "rows": rows,
    }
    if a.storm is not None:
        same = sum(1 for *_, ok in a.storm if ok)
        lines.append(f"Storm agrees on {same} of {len(a.storm)} numbers (exact fractions)")
        lines += [
            f"  {name}: ours {ours}, Storm {theirs}  DIFFERS"
            for name, ours, theirs, ok in a.storm
            if not ok
        ]
        data["storm"] = [
            {"question": q, "ours": str(o), "storm": str(t), "agrees": ok}
            for q, o, t, ok in a.storm
        ]
    if a.plot is not None:
        lines.append(f"plot: {a.plot}")
        data["plot"] = str(a.plot)
    return data, lines


_RENDER: dict[str, Callable[[Any, Any], Lines]] = {
    "election": _election,
    "ringsize": _ringsize,
    "compose": _compose,
    "prism-sle": _prism,
    "recovery": _recovery,
    "ac-loss": _ac_loss,
}
"""Each study's result as JSON data and as its table."""
