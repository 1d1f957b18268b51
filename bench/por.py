"""Partial-order reduction (issue 15): states and time with and without it, in one run.

Every row checks the safety properties of one model (``rolltrack check ARGS --safety-only``,
or the one property named) twice, without and with ``--reduction por``, and prints the states
and seconds of each and the ratios (unreduced / reduced: above 1 is a gain). Verdicts are
compared on every row (``same``). With ``--symmetry`` both runs are rotation-reduced too, so
the ratio is what the partial-order reduction adds on top of symmetry.

Then the safety fast path (`protocol.system.System.next_keys`: next keys without actions or
`Fraction` s) against the full successors on the same models, unreduced, in the same run.
"""

from __future__ import annotations

import argparse
import time

from protocol.checker import check, explore
from protocol.checker.properties import Property
from protocol.system import System
from specs.commands import check as check_command
from specs.commands.models import build_model

ROWS: list[tuple[str, str | None, bool]] = [
    ("election -n 4", "at most one leader", False),
    ("election -n 4", "at most one leader", True),
    ("election -n 4", None, False),
    ("election -n 4", None, True),
    ("election -n 5 --ids 3", "at most one leader", True),
    ("election -n 3 --variant no-rounds-non-fifo", None, True),
    ("election -n 3 --variant no-clash-bit", None, False),
    ("mutex", None, False),
    ("token-ring -n 6", None, False),
    ("ac -n 3", None, False),
    ("loop -n 3", None, False),
    ("ringsize -n 3", None, True),
    ("recovery", None, False),
    ("controller -n 2", None, False),
]
"""(model arguments, one property or every safety one, symmetry)."""


def build(argv: str, only: str | None) -> tuple[System, list[Property]]:
    """The model and safety properties ``rolltrack check ARGV`` builds."""
    parser = argparse.ArgumentParser()
    check_command.register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["check", *argv.split()])
    built = build_model(args)
    props = [p for p in built.properties if not p.kind.liveness]
    return built.system, [p for p in props if only is None or p.name == only]


def main() -> None:
    head = f"{'model':<44} {'sym':<4} {'states':>9} {'por':>9} {'ratio':>6} "
    head += f"{'s':>6} {'por s':>6} {'ratio':>6}  same"
    print(head)
    for argv, only, sym in ROWS:
        system, props = build(argv, only)
        start = time.perf_counter()
        full = check(system, props, symmetry=sym)
        full_s = time.perf_counter() - start
        system, props = build(argv, only)  # fresh memo tables: no head start
        start = time.perf_counter()
        red = check(system, props, symmetry=sym, reduction="por")
        red_s = time.perf_counter() - start
        same = {k: d.status for k, d in full.discoveries.items()} == {
            k: d.status for k, d in red.discoveries.items()
        }
        label = argv + (f" [{only}]" if only else "")
        print(
            f"{label:<44} {'yes' if sym else 'no':<4} {full.states:>9,} {red.states:>9,} "
            f"{full.states / red.states:>5.2f}x {full_s:>6.2f} {red_s:>6.2f} "
            f"{full_s / red_s:>5.2f}x  {same}"
        )
    fast_path()


FAST_ROWS: list[tuple[str, str | None, bool]] = [
    ("election -n 5 --ids 3", "at most one leader", False),
    ("election -n 5 --ids 3", "at most one leader", True),
    ("election -n 4", None, False),
]


def fast_path() -> None:
    print(
        f"{'fast path: model':<44} {'sym':<4} {'states':>9} "
        f"{'full/s':>9} {'fast/s':>9} {'ratio':>6}"
    )
    for argv, only, sym in FAST_ROWS:
        from protocol.checker import Symmetry

        rates = []
        for fast in (False, True):
            system, props = build(argv, only)
            start = time.perf_counter()
            exp = explore(system, props, symmetry=Symmetry(system) if sym else None, fast=fast)
            rates.append(len(exp.graph) / (time.perf_counter() - start))
        label = argv + (f" [{only}]" if only else "")
        print(
            f"{label:<44} {'yes' if sym else 'no':<4} {len(exp.graph):>9,} {rates[0]:>9,.0f} "
            f"{rates[1]:>9,.0f} {rates[1] / rates[0]:>5.2f}x"
        )


if __name__ == "__main__":
    main()
