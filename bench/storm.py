"""Our exact Markov engine against Storm's, on the same exported models (issue 16).

For each model, in the same run: the seconds our engine takes to answer the study's questions
exactly (the baseline: building the study, minus exploring the same model again on its own),
the seconds Storm 2.0 takes to parse the DRN and answer the same questions with its exact
(rational) engine, and the ratio. The models are `specs.export`'s studies; exploring is
common to both and not counted. Needs the optional ``storm`` extra.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from fractions import Fraction

from protocol.checker import storm
from protocol.checker.export import to_drn
from specs.export import Study, election, loop, recovery, ringsize


def _explore_election(n: int, k: int, links: str) -> None:
    from protocol.network import Order
    from specs.election_analysis import election_chain

    election_chain(n, k, order=Order(links))


def _explore_ringsize() -> None:
    from protocol.network import Order
    from specs.ringsize import ringsize_chain

    ringsize_chain(3, 2, order=Order.UNORDERED)


def _explore_loop() -> None:
    from protocol.checker import explore
    from protocol.checker.markov import chain_of
    from specs.loop import chain, hormone_system
    from specs.loop_params import LoopParams, Reading, hormone

    params = LoopParams.smallest(3, delay=1).but(numbers=4)
    chain_of(explore(hormone_system(chain(3), hormone(Reading.PAPER, params), delay=1)))


def _explore_recovery() -> None:
    from protocol.recovery import Advance
    from specs.recovery_analysis import lossy_recovery_chain

    lossy_recovery_chain(3, "fixed", Advance.SETTLE, steps=2, delay=1, loss=Fraction(1, 10))


CASES: tuple[tuple[str, Callable[[], Study], Callable[[], None]], ...] = (
    (
        "election 4,4 fifo",
        lambda: election(4, 4, exact=True),
        lambda: _explore_election(4, 4, "fifo"),
    ),
    (
        "election 3,2 unordered",
        lambda: election(3, 2, links="unordered", exact=True),
        lambda: _explore_election(3, 2, "unordered"),
    ),
    (
        "ringsize 3,2 unordered",
        lambda: ringsize(3, 2, links="unordered", exact=True),
        _explore_ringsize,
    ),
    ("false loop R=4", lambda: loop(numbers=4, exact=True), _explore_loop),
    (
        "recovery 3 modules, loss 1/10",
        lambda: recovery(3, steps=2, loss=Fraction(1, 10), exact=True),
        _explore_recovery,
    ),
)


def _seconds(work: Callable[[], object]) -> float:
    start = time.perf_counter()
    work()
    return time.perf_counter() - start


def main() -> None:
    if not storm.available():
        print("storm: stormpy is not installed (pip install 'rolltrack[storm]'): skipped")
        return
    print(f"{'model':<30} {'states':>7} {'ours s':>8} {'Storm s':>8} {'ours/Storm':>10}")
    for name, build, explore_only in CASES:
        start = time.perf_counter()
        study = build()  # explore, then answer every question exactly
        ours = max(time.perf_counter() - start - _seconds(explore_only), 1e-6)
        drn, formulas = to_drn(study.model), [q.formula for q in study.queries]
        start = time.perf_counter()
        storm.solve(drn, formulas)
        theirs = time.perf_counter() - start
        states = study.model.states
        print(f"{name:<30} {states:>7,} {ours:>8.2f} {theirs:>8.2f} {ours / theirs:>10.1f}")


if __name__ == "__main__":
    main()
