"""The late command (section 7.1): TURN during the forward fall, with and without the fix.

The paper: "the transition from forward rolling gait to a turning gait failed occasionally
if the switch command is not issued remotely in time during falling forward". `late_study`
sends TURN at `PHASES` moments spread over one rolling cycle, once to the paper's program
(a command switches the gait at the next pass, `switch_at_landing` off) and once to the fixed
one (a module switches only in a pass where it does not read TIPPING, i.e. between a fall and
the next), and counts the gait switches made mid-fall (the mode layer's ``late`` monitor) and
the falls within `AFTER` seconds.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from sim.scenarios.turn import TurnConfig, TurnResult, run

__all__ = ["AFTER", "PHASES", "late_study"]

AFTER = 4.0
"""Seconds of turning after each command."""
PHASES = tuple(0.05 * k for k in range(8))
"""Offsets of the command after the loop has rolled for 1 s, s (a cycle is about 0.4 s)."""


def late_study(
    *,
    modules: int = 6,
    gamma: float = 10.0,
    connectors: str = "soft",
    counter_balance: bool = True,
    phases: Sequence[float] = PHASES,
    rolling_at: float = 1.3,
) -> dict[str, list[TurnResult]]:
    """Runs at every phase for the paper's program (``paper``) and the fixed one (``fixed``)."""
    out: dict[str, list[TurnResult]] = {"paper": [], "fixed": []}
    for name, at_landing in (("paper", False), ("fixed", True)):
        for phase in phases:
            out[name].append(
                run(
                    TurnConfig(
                        modules=modules,
                        gamma=gamma,
                        connectors=connectors,
                        counter_balance=counter_balance,
                        seconds=AFTER,
                        switch_at_landing=at_landing,
                        command_at=rolling_at + 1.0 + phase,
                    )
                )
            )
    return out


def tally(results: dict[str, list[TurnResult]]) -> dict[str, dict[str, Any]]:
    """Per program: runs, runs with a mid-fall switch, modules switched mid-fall, falls."""
    return {
        name: {
            "runs": len(rs),
            "runs_switched_mid_fall": sum(1 for r in rs if r.late_switches),
            "modules_switched_mid_fall": sum(r.late_switches for r in rs),
            "falls": sum(1 for r in rs if r.fell),
        }
        for name, rs in results.items()
    }
