"""Who drives a module's joints while the module program runs: the per-module host.

The verified module program (`protocol.controller.program`) runs unchanged in
`sim.bridge.Bridge`; it decides the *mode* of each module, and only its recovery layer
actuates. The rolling gait is not part of the verified program (it maps raw accelerometer
vectors to joint angles, Eq 1). The host arbitrates, each control period, after the bridge
has stepped every module (messages, ``Sense(Orientation)``, ``Tick``):

- **ROLL** and **TURN**: the reactive gait (`sim.controllers.ReactiveGait`) is fed
  ``Sense(vector)`` with the module's raw accelerometer reading and its ``Actuate`` drives
  the joints: the rolling gait in ROLL, the turning gait (``turn_gait``, `sim.turning`: the
  roll twist of section 5) in TURN, or the rolling gait if none is given. The gait starts
  afresh (state ``None``) each time the module enters a moving mode, so a pose from before
  a fall is never replayed.
- **RECOVERY**: the recovery layer's ``Actuate`` effects drive the joints, not as a jump: each
  new target starts a *ramp*, the joint targets moving along the straight line from the
  previous step's pose to the new one in ``duration`` seconds, all three joints starting and
  stopping together (`Ramp`). The kinematics checks every plan along exactly that line
  (`kinematics.plan_checks`, check 3); position servos that each stop on arrival leave it and
  open the repaired table by 0.49 k (``docs/findings.md``, Kinematics).
- **IDLE** and **STOPPED** (and a module not running): the joints hold the last target.

`ramp_duration` derives ``duration`` from the plan's largest angle change per step and the
joints' speed; `sim.scenarios.program.settle_ticks` turns it into the program's ``settle``.
The host also notes each module's recovery step (``Note("step", s)``) into the bridge's notes,
so the trajectory's step column shows it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from protocol.automaton import Actuate, Note, Sense, Stack
from protocol.controller import layer_state, mode_of
from protocol.modes import Mode
from protocol.plan import Plan
from sim.bridge import Bridge
from sim.controllers import Angles, GaitMapping, ReactiveGait

__all__ = ["TRACKING_SHARE", "ProgramHost", "Ramp", "largest_change", "ramp_duration"]

TRACKING_SHARE = 0.5
"""The share of the joints' top speed a ramp asks for. A position servo follows a ramp only
with speed to spare: under the loop's weight it lags, and at the full top speed it cannot catch
up before the next step. Half leaves the other half for the lag (the tracking error is
measured and reported by `sim.scenarios.recover`)."""


def largest_change(plan: Plan) -> float:
    """The largest change of any joint of any module from one step of ``plan`` to the next,
    degrees."""
    table = plan.table
    return max(
        (
            abs(b[j] - a[j])
            for s in range(1, len(table))
            for a, b in zip(table[s - 1], table[s], strict=True)
            for j in range(3)
        ),
        default=0.0,
    )


def ramp_duration(plans: Sequence[Plan], speed: float, *, share: float = TRACKING_SHARE) -> float:
    """Seconds a recovery step's ramp takes: the largest change per step of any of ``plans``
    at ``share`` of the joint speed ``speed`` (rad/s).

    >>> from protocol.plan import Plan
    >>> toy = Plan.toy(modules=3, steps=3)  # pitch 0 -> 1 -> 2, yaw by hop: 1 degree a step
    >>> round(ramp_duration([toy], math.radians(2.0)), 6)  # 1 degree at 1 degree/s
    1.0
    """
    if not (speed > 0 and 0 < share <= 1):
        raise ValueError(f"need speed > 0 and 0 < share <= 1, got {speed}, {share}")
    return max(largest_change(p) for p in plans) / math.degrees(speed * share)


@dataclass(frozen=True, slots=True)
class Ramp:
    """Joint targets moving linearly from ``start`` to ``end`` over ``[t0, t0 + duration]``."""

    start: Angles
    end: Angles
    t0: float
    duration: float

    def at(self, now: float) -> Angles:
        """The target at ``now`` (``start`` before the ramp, ``end`` after it).

        >>> Ramp((0.0, 90.0, 0.0), (10.0, 90.0, -10.0), 1.0, 2.0).at(1.5)
        (2.5, 90.0, -2.5)
        """
        u = 1.0 if self.duration <= 0 else min(1.0, max(0.0, (now - self.t0) / self.duration))
        a, b = self.start, self.end
        return (a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1]), a[2] + u * (b[2] - a[2]))

    def done(self, now: float) -> bool:
        """Whether the ramp has arrived."""
        return now >= self.t0 + self.duration - 1e-9


class ProgramHost:
    """Arbitrates every module's joints between the program's recovery and the gait.

    Parameters
    ----------
    stack
        The program every module runs (the bridge's automaton), to read modes and steps.
    start
        Each module's joint targets at the start of the run (what IDLE holds first).
    gait
        The rolling gait's mapping (`sim.gaits`); ``None`` holds the pose in ROLL and TURN.
    duration
        Seconds of each recovery step's ramp (`ramp_duration`).
    turn_gait
        The mapping TURN runs (`sim.turning.turning_mapping`); ``None``: TURN rolls.
    """

    def __init__(
        self,
        stack: Stack,
        start: Sequence[Angles],
        *,
        gait: GaitMapping | None,
        duration: float,
        turn_gait: GaitMapping | None = None,
    ) -> None:
        self.stack, self.duration = stack, duration
        self.gait = None if gait is None else ReactiveGait(gait)
        self.turn_gait = self.gait if turn_gait is None else ReactiveGait(turn_gait)
        n = len(start)
        self.targets: list[Angles] = list(start)
        self.modes: list[Mode | None] = [None] * n
        self.ramps: list[Ramp | None] = [None] * n
        self.overlaps = 0
        """Recovery targets that came before the previous ramp had arrived (settle too short)."""
        self._gait_states: list[Angles | None] = [None] * n
        self._seen = [0] * n
        self._steps: list[int] = [-1] * n

    def restart(self, module: int) -> None:
        """The module rebooted: its host forgets the gait and the ramp, and holds its pose."""
        self.ramps[module] = None
        self._gait_states[module] = None
        self.modes[module] = None

    def control(
        self, now: float, bridge: Bridge[object], vectors: Sequence[Angles]
    ) -> list[Angles]:
        """The joint targets of every module now (called once per control period, after the
        bridge's step)."""
        for i, state in enumerate(bridge.states):
            mode = mode_of(self.stack, state)
            if mode is not self.modes[i] and mode is not None and mode.moving:
                self._gait_states[i] = None  # the gait starts afresh in a moving mode
            self.modes[i] = mode
            self._note_step(i, state, bridge, now)
            fresh = bridge.actuations[i] != self._seen[i]
            self._seen[i] = bridge.actuations[i]
            if mode is Mode.RECOVERY:
                self._recover(i, now, bridge.joints[i] if fresh else None)
            elif mode is not None and mode.moving:
                self.ramps[i] = None
                self._roll(i, vectors[i], turning=mode is Mode.TURN)
            else:
                self.ramps[i] = None
        return list(self.targets)

    def _recover(self, i: int, now: float, new: Angles | None) -> None:
        ramp = self.ramps[i]
        if new is not None:
            if ramp is not None and not ramp.done(now):
                self.overlaps += 1
            start = self.targets[i] if ramp is None else ramp.at(now)
            ramp = self.ramps[i] = Ramp(start, new, now, self.duration)
        if ramp is not None:
            self.targets[i] = ramp.at(now)

    def _roll(self, i: int, vector: Angles, *, turning: bool = False) -> None:
        gait = self.turn_gait if turning else self.gait
        if gait is None:
            return
        outcome = gait.step(self._gait_states[i], Sense(vector))[0]
        self._gait_states[i] = outcome.state
        for effect in outcome.effects:
            if isinstance(effect, Actuate):
                self.targets[i] = effect.joints

    def _note_step(self, i: int, state: object, bridge: Bridge[object], now: float) -> None:
        recovery = layer_state(self.stack, state, "recovery")
        step = getattr(recovery, "step", -1)
        if step != self._steps[i]:
            self._steps[i] = step
            if step >= 0:
                bridge.notes.append((now, i, Note("step", step)))
