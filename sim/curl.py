"""The curling gait: a snake's modules bend their pitch and yaw until its ends meet.

What starts it is a remote command to the snake, `Curl`, broadcast to every module: "curl
into a loop of N". Every module does the same thing with it -- no ids, no messages, no
position in the chain: it ramps its joints from where they are to the regular N-gon's
``{180/N, 90, 180/N}`` (`sim.layout.ModuleLayout.regular_angles`: {30, 90, 30} for six) in
``seconds``, all three joints starting and stopping together, and holds them there. A chain
of N modules all at those angles *is* the loop, so its free ends arrive face to face (the
curl is the recovery plans' first step: the loop closes at the pose recovery starts from).
Lying on its side, the pitch and yaw axes are vertical, so the curl works only against floor
friction, not gravity.

The curl is a behaviour of a module that is not in a loop: `CurlHost` (a
`sim.host.ProgramHost`) drives it only while the verified program's mode is IDLE, and drops it
for good once the program leaves IDLE (the loop closed, and recovery or a gait took the
joints). It is not part of the verified program, as the rolling gait is not: the program
needs no change -- it already goes from IDLE to RECOVERY when a closed loop lies flat
(`protocol.modes`, ``roll_before_size`` off), and the checker verifies a chain that closes
(``tests/specs/test_controller_e2e.py``). The command carries N because a chain knows no
size (ring size runs only in a loop); an operator who says the wrong N curls the snake into
an arc whose ends never meet, and the program stays IDLE (``docs/findings.md``).

Examples
--------
>>> Curl(6).angles
(30.0, 90.0, 30.0)
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from dataclasses import dataclass

from protocol.automaton import Stack
from protocol.modes import Mode
from sim.bridge import Bridge
from sim.controllers import Angles, GaitMapping
from sim.host import ProgramHost, Ramp
from sim.layout import superbot_layout

__all__ = ["Curl", "CurlHost"]


@dataclass(frozen=True, slots=True)
class Curl:
    """The remote command "curl into a loop of ``modules``" (module docstring)."""

    modules: int

    @property
    def angles(self) -> Angles:
        """The joints every module curls to: the regular ``modules``-gon's."""
        return superbot_layout().regular_angles(self.modules)


class CurlHost(ProgramHost):
    """`sim.host.ProgramHost` with the curl as the IDLE behaviour of a commanded module."""

    def __init__(
        self,
        stack: Stack,
        start: Sequence[Angles],
        *,
        gait: GaitMapping | None,
        duration: float,
        seconds: float,
    ) -> None:
        super().__init__(stack, start, gait=gait, duration=duration)
        self.seconds = seconds
        self.curls: list[Ramp | None] = [None] * len(start)
        self.curled: list[float | None] = [None] * len(start)
        """When each module's curl ramp arrived (None: not yet, or never commanded)."""

    def command(self, module: int, cmd: Hashable, now: float) -> bool:
        """Hand ``module`` a remote command; whether it curls (only a `Curl` in IDLE does)."""
        if not isinstance(cmd, Curl) or self.modes[module] not in (None, Mode.IDLE):
            return False
        self.curls[module] = Ramp(self.targets[module], cmd.angles, now, self.seconds)
        return True

    def control(
        self, now: float, bridge: Bridge[object], vectors: Sequence[Angles]
    ) -> list[Angles]:
        """The program's arbitration, then the curl for modules still IDLE."""
        super().control(now, bridge, vectors)
        for i, ramp in enumerate(self.curls):
            if ramp is None:
                continue
            if self.modes[i] not in (None, Mode.IDLE):
                self.curls[i] = None  # the program has the joints now
                continue
            self.targets[i] = ramp.at(now)
            if ramp.done(now) and self.curled[i] is None:
                self.curled[i] = now
        return list(self.targets)
