"""Ring-size error on rings too big to explore: seeded sampling with a confidence interval.

The exact error (`specs.ringsize.ringsize_error`) stops near a million states: N = 5 with
three ids, N = 6 with two. The paper's loops have 6, 8 and 10 modules. `sample_error` runs
the same `protocol.ringsize.RingSize` automaton on the same `protocol.system.System` as the
exact analysis, one random schedule per run, and counts the runs whose final estimate is
wrong. Modules start when the scheduler (or a first message) wakes them
(`protocol.network.Startup.INTERLEAVED`), so a run draws ids one at a time instead of
branching ``ids ** N`` ways at once.

Why one random schedule per run is enough: on FIFO links every scheduler gives the same
error, whether the modules start together or interleaved (exhaustive for N = 3 and 4 with
two ids in `tests/specs/test_ringsize_sampling.py`, N = 5 by ``make test-long``). The interval is
Wilson's score interval, which stays inside [0, 1] and is honest for counts near 0, where the
interesting errors are.
"""

from __future__ import annotations

import math
import random
import time
from dataclasses import dataclass

from protocol.checker.simulate import draw_branch
from protocol.guard import checkpoint
from protocol.network import Order, Startup
from protocol.ringsize import SizeState
from protocol.system import System, View
from specs.registry import SpecError
from specs.ringsize import ringsize_system, wrong_final_estimate

__all__ = ["ErrorSample", "run_once", "sample_error", "wilson"]

MAX_MODULES = 64
MAX_IDS = 4096
"""Sampling limits: a draw lists every id as an outcome, and a run takes about N^3 steps."""
MAX_RUNS = 1_000_000
"""The most runs of ``--sample``: 10 modules run about 60 a second, so this is hours."""

Z95 = 1.959963984540054
"""The two-sided 95% quantile of the standard normal."""


@dataclass(frozen=True)
class ErrorSample:
    """``wrong`` of ``runs`` seeded runs ended with a wrong estimate."""

    modules: int
    ids: int
    runs: int
    wrong: int
    mean_steps: float
    seconds: float
    seed: int

    @property
    def estimate(self) -> float:
        return self.wrong / self.runs

    @property
    def interval(self) -> tuple[float, float]:
        """Wilson's 95% score interval for the error probability."""
        return wilson(self.wrong, self.runs)


def wilson(successes: int, trials: int, z: float = Z95) -> tuple[float, float]:
    """Wilson's score interval for a binomial proportion (``z`` = 1.96: 95%). Its ends at
    no successes and at all are exactly 0 and 1 (in floating point ``centre - half`` can
    come out a hair above 0 or ``centre + half`` below 1, putting the estimate outside its
    own interval)."""
    if trials <= 0 or not 0 <= successes <= trials:
        raise ValueError(f"need 0 <= successes <= trials and trials > 0, got {successes}/{trials}")
    p = successes / trials
    denominator = 1 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denominator
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / denominator
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == trials else min(1.0, centre + half)
    return low, high


def run_once(system: System, rng: random.Random, *, max_steps: int) -> tuple[View, int]:
    """One run to quiescence under a uniformly random scheduler: its last state, and steps."""
    _, key = draw_branch(rng, system.initial())
    for steps in range(max_steps + 1):
        successors = system.successors(key)
        if not successors:
            view = system.view(key)
            if not all(isinstance(s, SizeState) for s in view.modules):
                raise AssertionError("a run ended quiet with a module that never started")
            return view, steps
        _, branches = rng.choice(successors)
        _, key = draw_branch(rng, branches)
    raise AssertionError(f"a run did not go quiet within {max_steps} steps")


def sample_error(
    n: int, ids: int, *, runs: int, seed: int = 0, order: Order = Order.FIFO
) -> ErrorSample:
    """Estimate P(the final estimate is wrong) from ``runs`` seeded runs."""
    if runs < 1:
        raise SpecError(f"--sample needs at least 1 run, got {runs}")
    if runs > MAX_RUNS:
        raise SpecError(
            f"--sample takes at most {MAX_RUNS:,} runs (10 modules run about 60 a second: "
            f"that is hours), got {runs:,}"
        )
    if n > MAX_MODULES or ids > MAX_IDS:
        raise SpecError(
            f"--sample takes up to {MAX_MODULES} modules and {MAX_IDS} ids (every draw lists "
            f"its ids; a run takes about N^3 steps), got {n} and {ids}"
        )
    system = ringsize_system(n, ids, order=order, startup=Startup.INTERLEAVED)
    rng = random.Random(seed)
    # Every message moves one hop; an estimate rises at most N - 2 times and each rise sends
    # at most N messages N hops: far below this cap, which only guards against a hang.
    cap = 50 * n**3 + 1000
    start = time.perf_counter()
    is_wrong = wrong_final_estimate(n)
    wrong = total = 0
    for done in range(runs):
        checkpoint(done, runs, unit="runs")  # progress, and the budgets of a guard in force
        end, steps = run_once(system, rng, max_steps=cap)
        wrong += is_wrong(end)
        total += steps
    return ErrorSample(
        modules=n,
        ids=ids,
        runs=runs,
        wrong=wrong,
        mean_steps=total / runs,
        seconds=time.perf_counter() - start,
        seed=seed,
    )


TABLE_MODULES = (6, 8, 10)
TABLE_IDS = (2, 3, 4, 8, 16)


def table(runs: int = 2000, seed: int = 0) -> str:
    """The markdown table of docs/findings.md: the paper's loop sizes against the id range."""
    rows = [
        "| N | R | wrong runs | P(wrong) | 95% interval | mean steps | s |",
        "|---|---|---|---|---|---|---|",
    ]
    for n in TABLE_MODULES:
        for ids in TABLE_IDS:
            e = sample_error(n, ids, runs=runs, seed=seed)
            lo, hi = e.interval
            rows.append(
                f"| {n} | {ids} | {e.wrong} / {e.runs} | {e.estimate:.4f} | "
                f"[{lo:.4f}, {hi:.4f}] | {e.mean_steps:.0f} | {e.seconds:.1f} |"
            )
            print(rows[-1], flush=True)
    return "\n".join(rows)


if __name__ == "__main__":
    import sys

    print(table(*(int(a) for a in sys.argv[1:3])))
