"""Sweeps of loop detection over every configuration: parameter tables, verdicts, AC.

Too heavy for CI in full. The sweeps ``docs/findings.md`` shows are sweep files
(``sweeps/timeout_table.toml``, ``loop_verdicts_n6.toml``, ``loop_verdicts_n8.toml``,
``ac_two_modules.toml``, ``ac_pass_n3.toml``) whose results are committed in
``results/sweeps/NAME``; ``python -m sweep.findings table|verdicts|ac`` runs them (one cell at
a time, resuming: what is committed is not run again) and prints what the findings show, and
``tests/sweep/test_findings_tables.py`` checks the committed numbers against those files.
``python -m sweep.findings charts`` writes the findings' counterexamples to ``docs/loop/``
(`write_charts`). This module runs no sweep itself: the sweep package drives it, not the
other way round.

- `smallest_timeout`: the smallest ``T`` with no false loop from power-up over every
  FRONT/BACK configuration of ``n`` modules (fixed reading), found by the checker;
- `verdicts`: how many configurations each reading gets right, by kind of configuration;
- `ac_sweep`: AC over every configuration of ``n`` modules on six ports, a link removed.
"""

from __future__ import annotations

import sys
import time
from collections import Counter
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from protocol.checker import Trace, check, render_text
from protocol.checker.msc import write_msc
from protocol.checker.timing import settling_time, terminal_values
from protocol.enumerate import configurations
from protocol.groundtruth import misoriented_loops, rolling_loops
from protocol.hormone import Hormone
from protocol.system import System
from protocol.topology import Topology
from specs.loop import (
    AC_KINDS,
    AC_TYPES,
    LOOP_TRUTH,
    NO_FALSE_LOOP,
    ac_properties,
    ac_system,
    chain,
    flags,
    hormone_system,
    loop_properties,
    ring,
    truth_of,
)
from specs.loop_params import LoopParams, Reading, hormone, min_timeout
from specs.loop_params import adaptive_communication as make_ac

__all__ = [
    "ACSweep",
    "TimeoutRow",
    "ac_sweep",
    "finding_traces",
    "kind_of",
    "smallest_timeout",
    "timeout_table",
    "verdicts",
    "write_charts",
]


def _fb(n: int) -> list[Topology]:
    """FRONT/BACK configurations, the consistently oriented chain first (it is the worst)."""
    return sorted(
        configurations(n, "F,B"), key=lambda t: not all(lk.is_back_to_front for lk in t.links)
    )


def _free_of_false_loops(
    topologies: Iterable[Topology], h: Hormone, delay: int
) -> tuple[bool, int]:
    """Whether no false loop is reachable from power-up on each topology; states explored."""
    states = 0
    for t in topologies:
        system = hormone_system(t, h, delay=delay, oriented=True)
        result = check(system, [loop_properties()[0]])
        states += result.states
        if result.discoveries[NO_FALSE_LOOP].status != "holds":
            return False, states
    return True, states


@dataclass(frozen=True)
class TimeoutRow:
    """One cell of the timeout table."""

    modules: int
    delay: int
    period: int
    found: int  # the smallest T the checker accepts
    formula: int
    configurations: int
    states: int
    seconds: float


def smallest_timeout(n: int, delay: int, period: int | None = None) -> TimeoutRow:
    """The smallest ``T`` with no false loop on every configuration, by the checker.

    Binary search (a larger ``T`` only delays ``isInLoop``, so the answer is monotone), then
    both ``T`` and ``T - 1`` are checked again on every configuration.
    """
    start = time.perf_counter()
    base = LoopParams.smallest(n, delay=delay)
    params = base if period is None else base.but(period=period)
    tops = _fb(n)
    formula = min_timeout(n, delay, params.period)
    total = 0

    def holds(t: int) -> bool:
        nonlocal total
        ok, states = _free_of_false_loops(
            tops, hormone(Reading.FIXED, params.but(timeout=t)), delay
        )
        total += states
        return ok

    lo, hi = 1, formula + 2
    while lo < hi:
        mid = (lo + hi) // 2
        lo, hi = (lo, mid) if holds(mid) else (mid + 1, hi)
    assert holds(lo) and (lo == 1 or not holds(lo - 1))
    seconds = time.perf_counter() - start
    return TimeoutRow(n, delay, params.period, lo, formula, len(tops), total, seconds)


def timeout_table(ns: Sequence[int], delays: Sequence[int]) -> Iterator[TimeoutRow]:
    """`smallest_timeout` for every ``n`` and ``D``, with ``G`` at its smallest live value."""
    for n in ns:
        for d in delays:
            yield smallest_timeout(n, d)


def render_timeouts(rows: Iterable[TimeoutRow]) -> str:
    """The table as Markdown."""
    lines = [
        "| n | D | G | smallest T (checker) | G + (n-2)D + 1 | configurations | states | s |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        formula = str(r.formula) if r.modules >= 3 else "1 (no FT&BK off a loop)"
        lines.append(
            f"| {r.modules} | {r.delay} | {r.period} | {r.found} | {formula} | "
            f"{r.configurations} | {r.states:,} | {r.seconds:.1f} |"
        )
    return "\n".join(lines)


def kind_of(topology: Topology) -> str:
    """Which kind of FRONT/BACK configuration: loop, cycle, or chain by its BK ends."""
    if rolling_loops(topology):
        return "rolling loop"
    if misoriented_loops(topology):
        return "mis-oriented cycle"
    if all(lk.is_back_to_front for lk in topology.links):
        return "oriented chain"
    ends = [m for m in range(topology.modules) if len(topology.connected_ports(m)) <= 1]
    heads = sum(1 for m in ends if truth_of(topology).types[m].value == "BK")
    return f"mis-oriented chain, {heads} BK end{'s' if heads != 1 else ''}"


READINGS: dict[str, dict[str, Any]] = {
    "paper": {},
    "paper + fresh numbers": {"fresh": True},
    "paper + fresh numbers + oriented types": {"fresh": True, "oriented": True},
    "fixed": {"fresh": True, "clear_off_loop": True, "oriented": True},
}
"""Readings compared by `verdicts`: the paper's, then the fixes added one at a time."""


def verdicts(n: int, delay: int) -> dict[str, Counter[str]]:
    """Per reading, per kind of configuration: how many settle to the right ``isInLoop``."""
    params = LoopParams.smallest(n, delay=delay)
    out: dict[str, Counter[str]] = {"configurations": Counter()}
    for t in configurations(n, "F,B"):
        kind = kind_of(t)
        out["configurations"][kind] += 1
        for name, options in READINGS.items():
            opts = dict(options)
            oriented = opts.pop("oriented", False)
            system = hormone_system(
                t, hormone(Reading.PAPER, params, **opts), delay=delay, oriented=oriented
            )
            result = check(system, loop_properties())
            right = terminal_values(result.exploration, flags) == {truth_of(t).in_loop}  # type: ignore[arg-type]
            out.setdefault(name, Counter())[kind] += right
    return out


@dataclass(frozen=True)
class ACSweep:
    """AC over many configurations: how many settle, and the worst settling time."""

    configurations: int
    settled: int
    worst: int | None  # None: some configuration never settles
    states: int
    seconds: float


def ac_sweep(
    n: int,
    *,
    period: int,
    delay: int,
    window: int | None = None,
    every: int = 1,
    oriented: bool = False,
    progress: bool = False,
) -> ACSweep:
    """AC on every ``every``-th configuration of ``n`` modules (six ports), a link removed."""
    start = time.perf_counter()
    reading = Reading.FIXED if oriented else Reading.PAPER
    ac = make_ac(reading, period=period, delay=delay, window=window)
    count = settled = states = 0
    worst: int | None = 0
    for i, t in enumerate(configurations(n)):
        if i % every:
            continue
        system = ac_system(t, ac, delay=delay, changes=1 if t.links else 0)
        result = check(system, ac_properties(ac))
        count, states = count + 1, states + result.states
        settled += result.ok
        for name in (AC_TYPES, AC_KINDS):
            bound = settling_time(result.exploration, name).bound  # type: ignore[arg-type]
            worst = None if bound is None or worst is None else max(worst, bound)
        if progress and count % 100 == 0:
            print(f"  {count} configurations, {settled} settled, worst {worst}", file=sys.stderr)
    return ACSweep(count, settled, worst, states, time.perf_counter() - start)


def finding_traces() -> dict[str, tuple[System, Trace, str]]:
    """The counterexamples ``docs/findings.md`` shows, by file name: system, trace, title."""
    small = LoopParams.smallest(3, delay=1)
    cases: dict[str, tuple[System, str, str]] = {
        "repeated-number": (
            hormone_system(chain(3), hormone(Reading.PAPER, small), delay=1),
            NO_FALSE_LOOP,
            "paper: the same random number twice, the second hormone is dropped, a false loop",
        ),
        "circulating": (
            hormone_system(
                chain(3), hormone(Reading.PAPER, small.but(period=1, timeout=3)), delay=1, changes=1
            ),
            LOOP_TRUTH,
            "paper, G = 1: two hormones in flight when the chain closes circulate for ever",
        ),
        "stale-flag": (
            hormone_system(ring(3), hormone(Reading.PAPER, small), delay=1, changes=1),
            LOOP_TRUTH,
            "paper: the loop opens and the new chain head keeps isInLoop = true for ever",
        ),
        "misoriented-cycle": (
            hormone_system(
                Topology.parse("0.B-1.F 1.B-2.B 2.F-0.F"), hormone(Reading.PAPER, small), delay=1
            ),
            NO_FALSE_LOOP,
            "paper: a cycle closed with BACK-BACK and FRONT-FRONT links declares a loop",
        ),
    }
    out = {}
    for name, (system, prop, title) in cases.items():
        found = check(system, loop_properties()).discoveries[prop]
        assert found.trace is not None, name
        out[name] = (system, found.trace, title)
    return out


def write_charts(folder: Path) -> list[Path]:
    """Each finding's counterexample as a message sequence chart and numbered text."""
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for name, (system, trace, title) in finding_traces().items():
        written.append(write_msc(system, trace, folder / f"{name}.svg", title=title))
        text = folder / f"{name}.txt"
        text.write_text(render_text(system, trace, title=title) + "\n")
        written.append(text)
    return written
