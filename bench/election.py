"""Itai–Rodeh election and ring size benchmark (issue 5).

- The largest election instance supported: N = 6 modules, ids 1..6, FIFO links. Time to
  build (explore the relative-round, one-scheduler, rotation-reduced chain) and solve it
  (exact expected rounds and P(elected within L rounds) for L = 1..5). Aim: under a minute.
- Baseline in the same run, N = 5 with ids 1..5: the same numbers from the full model (every
  scheduler; the core's floating-point policy iteration) against the one-scheduler exact
  chain. The ratio is what the commutation argument buys.
- Ring size N = 6, R = 2: exact error, and the same by 2,000 seeded runs (ratio of times);
  sampling on the paper's largest loop, N = 10, R = 4 (runs/s).
- The PRISM synchronous election N = 5, K = 4.
"""

from __future__ import annotations

import time

from specs.election_analysis import analyse_election, rounds_closed_form
from specs.prism_sle import PUBLISHED, analyse_sync
from specs.ringsize import ringsize_error
from specs.ringsize_sampling import sample_error


def _largest() -> None:
    start = time.perf_counter()
    a = analyse_election(6, 6)
    total = time.perf_counter() - start
    expected = a.expected_rounds[0]
    print(
        f"election N=6 K=6: {a.states:,} states, explore {a.explore_seconds:.1f} s, "
        f"solve {a.solve_seconds:.1f} s, total {total:.1f} s (aim < 60 s)"
    )
    print(f"  expected rounds {expected} = {float(expected):.12f}")
    print(f"  equals the closed form: {expected == rounds_closed_form(6, 6)}")
    print("  P(elected within L rounds): " + ", ".join(f"{float(lo):.6f}" for lo, _ in a.within))


def _baseline() -> None:
    start = time.perf_counter()
    full = analyse_election(5, 5, scheduled=False)
    full_s = time.perf_counter() - start
    start = time.perf_counter()
    one = analyse_election(5, 5, scheduled=True)
    one_s = time.perf_counter() - start
    print(
        f"election N=5 K=5, every scheduler (float): {full.states:,} states in {full_s:.1f} s; "
        f"one scheduler (exact): {one.states:,} states in {one_s:.1f} s"
    )
    gap = abs(float(full.expected_rounds[1]) - float(one.expected_rounds[0]))
    print(f"  same answer: {gap < 1e-9}")
    print(f"ratio every-scheduler / one-scheduler time: {full_s / one_s:.1f}x")


def _sampling(*, exact_seconds: float, exact: float) -> None:
    # The same N = 6, R = 2 by seeded runs, then the paper's largest loop (N = 10, R = 4).
    six = sample_error(6, 2, runs=2000)
    lo, hi = six.interval
    print(
        f"ring size N=6 R=2 sampled: {six.runs} runs in {six.seconds:.1f} s "
        f"({six.runs / six.seconds:.0f} runs/s, {six.runs * six.mean_steps / six.seconds:,.0f} "
        f"steps/s), P = {six.estimate:.4f} in [{lo:.4f}, {hi:.4f}] (exact {exact:.4f} inside: "
        f"{lo <= exact <= hi})"
    )
    print(f"ratio exact / 2000 sampled runs time: {exact_seconds / six.seconds:.2f}x")
    ten = sample_error(10, 4, runs=500)
    print(
        f"ring size N=10 R=4 sampled: {ten.runs} runs in {ten.seconds:.1f} s "
        f"({ten.runs / ten.seconds:.1f} runs/s, {ten.mean_steps:.0f} steps a run)"
    )


def main() -> None:
    _largest()
    _baseline()
    start = time.perf_counter()
    error = ringsize_error(6, 2)
    print(
        f"ring size N=6 R=2: P(wrong) = {error.high} = {float(error.high):.6f}, "
        f"{error.states:,} states, {time.perf_counter() - start:.1f} s"
    )
    _sampling(exact_seconds=time.perf_counter() - start, exact=float(error.high))
    start = time.perf_counter()
    sync = analyse_sync(5, 4)
    print(
        f"PRISM synchronous election N=5 K=4: {sync.expected_rounds} (published "
        f"{PUBLISHED[(5, 4)]}), {sync.states:,} states, {time.perf_counter() - start:.1f} s"
    )
