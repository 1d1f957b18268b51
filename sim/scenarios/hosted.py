"""Runs of the module program on a simulated loop: the engine, the host, and what is watched.

`hosted_engine` builds an `sim.scenarios.engine.Engine` whose bridge runs the program of a
`sim.scenarios.program.ProgramSetup` on every module (memoised: the program is pure) with a
`sim.host.ProgramHost` arbitrating the joints, the modules' accelerometers classified into
`protocol.orientation` classes (a FALLEN class only once it has been read for `FALLEN_HOLD`
seconds, `sim.orientation.SteadyFall`), and, for an oracle leader, the leader told at
power-up.
`Watch` follows the run after every control step: modes, the recovery's start and
termination, when the loop stood up (`Watch.stood`: every module back in a moving mode and
the loop's axle within 20° of horizontal, the UPRIGHT class of `sim.orientation`), and when
it rolled away (its centre a module length, 2k, from where it stood).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from protocol.automaton import Note, Update
from protocol.controller import LEADER_ORACLE, layer_state, mode_of
from protocol.election import Status
from protocol.modes import Mode
from sim.controllers import GaitMapping
from sim.gaits import DEFAULT_GAIT, GAITS, default_theta
from sim.host import ProgramHost
from sim.layout import superbot_layout
from sim.scenarios.config import ScenarioConfig, ScenarioError, SensorConfig
from sim.scenarios.configs import FALLEN_HOLD
from sim.scenarios.engine import Engine
from sim.scenarios.program import ProgramSetup
from sim.trajectory import JOINT_NAMES, TrajectoryRecorder

__all__ = [
    "FALLEN_HOLD",
    "STAND_TILT_DEG",
    "Watch",
    "hosted_engine",
    "program_sensors",
    "tracking_error",
]

STAND_TILT_DEG = 20.0
"""The loop stands when its axle is within this angle of horizontal (the UPRIGHT class)."""

MEMO = 200_000
"""Distinct program steps the bridge remembers (`sim.bridge.Bridge`, ``memo``)."""


def program_sensors(fallen_hold: float = FALLEN_HOLD) -> SensorConfig:
    """The sensors a hosted run feeds the program: orientation classes, debounced falls."""
    return SensorConfig(kind="orientation", fallen_hold=fallen_hold)


def hosted_engine(
    config: ScenarioConfig,
    setup: ProgramSetup,
    *,
    gait: str = DEFAULT_GAIT,
    leader: int | None = None,
    break_force: float | None = None,
    turn_gait: GaitMapping | None = None,
) -> tuple[Engine, ProgramHost]:
    """The engine and host that run ``setup``'s program on every module (module docstring)."""
    if gait not in GAITS:
        raise ScenarioError(f"unknown gait {gait!r} (gaits: {', '.join(GAITS)})")
    layout = superbot_layout()
    n = config.modules
    mapping = GAITS[gait].build(n, default_theta(n), layout)
    start = [layout.regular_angles(n)] * n
    host = ProgramHost(
        setup.stack, start, gait=mapping, duration=setup.duration, turn_gait=turn_gait
    )
    engine = Engine(
        config,
        setup.stack,
        timeouts=setup.timeouts(),
        host=host,
        memo=MEMO,
        break_force=break_force,
    )
    if leader is not None:
        engine.at(0.0, lambda e: tell_leader(e, leader))
    return engine, host


def tell_leader(engine: Engine, leader: int) -> None:
    """The checker's leader oracle: module ``leader`` leads, every other one does not."""
    for i in range(engine.config.modules):
        status = Status.LEADER if i == leader else Status.PASSIVE
        engine.bridge.feed(i, Update(LEADER_ORACLE, status), engine.world.time)


@dataclass
class Watch:
    """What happened in a hosted run, watched after every control step (module docstring)."""

    setup: ProgramSetup
    module_length: float
    recovery_started: float | None = None
    terminated: float | None = None
    stood: float | None = None
    stand_centre: tuple[float, float] | None = None
    rolled: float | None = None
    fell: float | None = None
    """When every module last began to read fallen (a fall seen by the program)."""
    modes: list[Mode | None] = field(default_factory=list)
    leader: int | None = None
    mismatches: int = 0
    relapses: int = 0
    """Times a module went back to IDLE from another mode (its loop detection said it is
    not, or no longer, in a loop)."""
    _notes_seen: int = 0
    _was_fallen: bool = False

    def reset(self) -> None:
        """Forget a finished recovery (the loop fell again)."""
        self.recovery_started = self.terminated = self.stood = None
        self.stand_centre = None
        self.rolled = None

    def __call__(self, engine: Engine) -> None:
        now, stack = engine.world.time, self.setup.stack
        self._read_notes(engine)
        modes = [mode_of(stack, s) for s in engine.bridge.states]
        if self.modes:
            self.relapses += sum(
                1
                for old, new in zip(self.modes, modes, strict=True)
                if new is Mode.IDLE and old is not None and old is not Mode.IDLE
            )
        self.modes = modes
        fallen = all(o is not None and getattr(o, "fallen", False) for o in engine.orientations)
        if fallen and not self._was_fallen:
            self.fell = now
        self._was_fallen = fallen
        if self.recovery_started is None:
            steps = [
                getattr(layer_state(stack, s, "recovery"), "step", -1) for s in engine.bridge.states
            ]
            if max(steps) >= 0:
                self.recovery_started = now
            return
        tilt = engine.recorder.tilts[-1]
        centre = engine.recorder.centres[-1]
        moving = all(m is not None and m.moving for m in self.modes)
        if self.stood is None and moving and tilt <= STAND_TILT_DEG:
            self.stood, self.stand_centre = now, (centre[0], centre[1])
        if self.stood is not None and self.rolled is None and self.stand_centre is not None:
            dx, dy = centre[0] - self.stand_centre[0], centre[1] - self.stand_centre[1]
            if math.hypot(dx, dy) >= self.module_length:
                self.rolled = now

    def _read_notes(self, engine: Engine) -> None:
        notes = engine.bridge.notes
        for when, module, note in notes[self._notes_seen :]:
            if not isinstance(note, Note):
                continue
            if note.kind == "recovery-terminated" and self.terminated is None:
                self.terminated = when
            elif note.kind == "leader":
                self.leader = module
            elif note.kind == "size-mismatch":
                self.mismatches += 1
        self._notes_seen = len(notes)


def tracking_error(recorder: TrajectoryRecorder, modes: tuple[str, ...] = ("RECOVERY",)) -> float:
    """The largest difference between a joint's target and its angle at any sample where its
    module was in one of ``modes``, degrees (0 if none)."""
    columns = {c: i for i, c in enumerate(recorder.columns)}
    worst = 0.0
    for row, row_modes in zip(recorder.rows, recorder.modes, strict=True):
        for i, mode in enumerate(row_modes):
            if mode is None or str(mode) not in modes:
                continue
            for joint in JOINT_NAMES:
                target = row[columns[f"m{i}_{joint}_target"]]
                angle = row[columns[f"m{i}_{joint}_angle"]]
                if isinstance(target, float) and isinstance(angle, float):
                    worst = max(worst, abs(target - angle))
    return worst


def summary_numbers(values: dict[str, Any]) -> dict[str, Any]:
    """``values`` with floats rounded to 4 decimals and numpy scalars made plain."""
    out: dict[str, Any] = {}
    for k, raw in values.items():
        v = raw.item() if isinstance(raw, np.generic) else raw
        out[k] = round(v, 4) if isinstance(v, float) else v
    return out
