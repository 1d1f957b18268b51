"""Scenario: the whole robot in one run -- roll, knocked flat, stand up, roll, TURN, ROLL.

``run(config, outputs)`` is what ``rolltrack sim complete`` and the tests call (a
`sim.scenarios.configs.CompleteConfig` and the `sim.scenarios.configs.Outputs` to write).
Nothing is reloaded between the phases: one world, one loop, the module program
(`protocol.controller.program`) running on every module from power-up, hosted as in
`sim.scenarios.recover`. A script (`Script`, watched after every control step) drives the
environment:

1. the loop stands on a module (stance ``module``); the program detects the loop, sizes it,
   elects a leader and rolls (every module in ROLL);
2. after `ROLL_SECONDS` of rolling a sideways push (`PUSH` N s for six modules, in proportion
   to the loop's mass for others, along the loop's axle) knocks it flat; every module reads
   FALLEN and switches to RECOVERY;
3. the hop-counted sequence for the side it fell on stands it up; every module rolls again;
4. after `ROLL_SECONDS` a TURN command is broadcast (every module hears it at once, as the
   checker's environment gives it); in TURN the host runs the turning gait (`sim.turning`,
   roll twist `TURN_GAMMA` with the counter-balance; `sim.scenarios.turn` measures it);
5. after `ROLL_SECONDS` a ROLL command; `ROLL_SECONDS` later the run ends.

Each phase has a deadline (`PHASE_BOUND`, or the recovery's bound from `sim.scenarios.recover`);
a phase that misses it ends the run with ``success`` false and the phase named. The run
writes one GIF or MP4 (``record``) and a timeline plot (``plot``: the mode of each module,
height, heading and speed against time, the push and commands marked).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from protocol.modes import Mode, Remote
from sim.gaits import default_theta
from sim.layout import superbot_layout
from sim.scenarios.config import ScenarioConfig, ScenarioError
from sim.scenarios.configs import CompleteConfig, Outputs
from sim.scenarios.engine import Engine
from sim.scenarios.hosted import (
    Watch,
    hosted_engine,
    program_sensors,
    summary_numbers,
)
from sim.scenarios.program import program_setup
from sim.scenarios.recover import time_bound
from sim.trajectory import axle_of
from sim.turning import turning_mapping

__all__ = [
    "FPS",
    "PHASES",
    "PUSH",
    "ROLL_SECONDS",
    "TURN_GAMMA",
    "CompleteConfig",
    "CompleteResult",
    "Outputs",
    "ScenarioError",
    "Script",
    "run",
]

ROLL_SECONDS = 3.0
"""How long each rolling phase lasts, simulated seconds."""
PUSH = 5.0
"""The sideways impulse that knocks a rolling loop of six flat, N s (`rolltrack sim roll
--push 5` knocks a standing one over); ``n / 6`` times it for ``n`` modules."""
PHASE_BOUND = 10.0
"""Seconds a phase other than the recovery may take to reach its goal."""
TURN_GAMMA = 5.0
"""The twist of the TURN phase, degrees: six rigidly docked modules turn at 5 with the
counter-balance without falling (docs/findings.md, *Turning (simulation)*)."""
FPS = 10.0
"""Frames of the video per simulated second, unless `Outputs.fps` says."""
PHASES = ("start", "roll", "push", "recover", "roll again", "turn", "roll on command", "done")


@dataclass
class Script:
    """The environment's side of the complete run: waits for each phase, then acts."""

    watch: Watch
    recovery_bound: float
    impulse: float = PUSH
    phase: str = "start"
    since: float = 0.0
    events: list[tuple[float, str]] = field(default_factory=list)
    failed: str | None = None
    distances: dict[str, float] = field(default_factory=dict)
    _mark: tuple[float, float] = (0.0, 0.0)

    def __call__(self, engine: Engine) -> None:
        now, modes = engine.world.time, self.watch.modes
        if self.phase == "done":
            return
        limit = self.recovery_bound if self.phase == "recover" else PHASE_BOUND
        if now - self.since > limit + (ROLL_SECONDS if self.phase != "push" else 0.0):
            self.failed = self.phase
            self._event(engine, f"{self.phase}: missed its bound")
            self.phase = "done"
            engine.stop()
            return
        if self.phase == "start" and modes and all(m is Mode.ROLL for m in modes):
            self._next(engine, "roll", "rolling")
        elif self.phase == "roll" and now - self.since >= ROLL_SECONDS:
            self._distance(engine, "roll")
            push(engine, self.impulse)
            self.watch.reset()
            self._next(engine, "push", f"push {self.impulse:g} N s")
        elif self.phase == "push" and all(m is Mode.RECOVERY for m in modes):
            self._next(engine, "recover", "fallen: RECOVERY")
        elif self.phase == "recover" and self.watch.rolled is not None:
            self._next(engine, "roll again", "stood up, rolling")
        elif self.phase == "roll again" and now - self.since >= ROLL_SECONDS:
            self._distance(engine, "roll again")
            engine.broadcast(Remote.TURN)
            self._next(engine, "turn", "TURN")
        elif self.phase == "turn" and now - self.since >= ROLL_SECONDS:
            self._distance(engine, "turn")
            engine.broadcast(Remote.ROLL)
            self._next(engine, "roll on command", "ROLL")
        elif self.phase == "roll on command" and now - self.since >= ROLL_SECONDS:
            self._distance(engine, "roll on command")
            self._next(engine, "done", "end")
            engine.stop()

    def _next(self, engine: Engine, phase: str, label: str) -> None:
        self._event(engine, label)
        self.phase, self.since = phase, engine.world.time
        centre = engine.recorder.centres[-1]
        self._mark = (centre[0], centre[1])

    def _event(self, engine: Engine, label: str) -> None:
        self.events.append((engine.world.time, label))

    def _distance(self, engine: Engine, phase: str) -> None:
        centre = engine.recorder.centres[-1]
        self.distances[phase] = math.hypot(centre[0] - self._mark[0], centre[1] - self._mark[1])


def push(engine: Engine, impulse: float) -> None:
    """A sideways impulse along the loop's axle, shared by the modules' FRONT blocks."""
    loop, world = engine.loop, engine.world
    axle = axle_of(loop)
    axle = axle / max(float(np.linalg.norm(axle)), 1e-9)
    force = impulse / (len(loop) * world.time_step)
    for module in loop.modules:
        world.apply_force(module.body, (float(axle[0] * force), float(axle[1] * force), 0.0))


@dataclass(frozen=True, slots=True)
class CompleteResult:
    """What the complete run measured."""

    modules: int
    seed: int
    success: bool
    failed_phase: str | None
    events: tuple[tuple[float, str], ...]
    """(simulated seconds, what happened)."""
    distances: dict[str, float]
    """Metres the loop's centre moved in each rolling phase."""
    modes_seen: tuple[str, ...]
    """Every mode any module was in, in the order first seen."""
    side_fallen: str | None
    time_to_stand: float | None
    """Seconds from the push to standing again."""
    seconds: float
    real_time_factor: float
    program_share: float
    ticks: str

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        data = summary_numbers(asdict(self))
        data["events"] = [[round(t, 3), label] for t, label in self.events]
        data["distances"] = {k: round(v, 3) for k, v in self.distances.items()}
        return data

    def render(self) -> str:
        """The timeline for people."""
        lines = [f"{t:7.2f} s  {label}" for t, label in self.events]
        moved = ", ".join(f"{k} {v:.2f} m" for k, v in self.distances.items())
        stand = "never" if self.time_to_stand is None else f"{self.time_to_stand:.1f} s"
        lines += [
            f"modes seen: {', '.join(self.modes_seen)}",
            f"fell on its {self.side_fallen or '?'} side; stood again {stand} after the push",
            f"distances: {moved}",
            f"result: {'complete' if self.success else f'FAILED in phase {self.failed_phase}'}",
            f"real-time factor {self.real_time_factor:.1f}x, program {self.program_share:.0%}",
            f"ticks: {self.ticks}",
        ]
        return "\n".join(lines)


def run(
    config: CompleteConfig, outputs: Outputs | None = None, *, gui: bool = False
) -> CompleteResult:
    """Run the complete scenario on the loop of ``config`` (module docstring), writing
    ``outputs`` (the timeline with the push and the commands marked)."""
    outputs = outputs or Outputs()
    modules = config.modules
    setup = program_setup(
        modules, config.table, params=config.params, torque=config.torque, **config.changes
    )
    recovery_bound = time_bound(setup)
    seconds = 4 * PHASE_BOUND + recovery_bound + 5 * ROLL_SECONDS
    scenario = ScenarioConfig(
        modules=modules,
        seconds=seconds,
        seed=config.seed,
        stance="module",
        sensors=program_sensors(config.fallen_hold),
        record=outputs.record_config(FPS, plot=False),
        params=replace(config.params, torque=setup.torque),
        gui=gui,
    )
    turn = turning_mapping(modules, default_theta(modules), superbot_layout(), gamma=TURN_GAMMA)
    engine, _ = hosted_engine(scenario, setup, gait=config.gait, turn_gait=turn)
    with engine:
        watch = Watch(setup, module_length=2 * engine.loop.layout.geometry.k)
        impulse = PUSH * modules / 6 if config.impulse is None else config.impulse
        script = Script(watch, recovery_bound, impulse)
        seen: list[str] = []
        engine.watch(watch)
        engine.watch(script)
        engine.watch(lambda e: _modes_seen(watch, seen))
        stats = engine.run(write=False)
        fallen = _side(engine)
        result = CompleteResult(
            modules=modules,
            seed=config.seed,
            success=script.phase == "done" and script.failed is None,
            failed_phase=script.failed,
            events=tuple(script.events),
            distances=dict(script.distances),
            modes_seen=tuple(seen),
            side_fallen=fallen,
            time_to_stand=_stand_time(script),
            seconds=stats.seconds,
            real_time_factor=stats.real_time_factor,
            program_share=stats.program_wall / stats.wall if stats.wall > 0 else 0.0,
            ticks=engine.describe(),
        )
        engine.write(stats, {"complete": result.to_json(), "config": config.to_mapping()})
        if outputs.plot is not None:
            from sim.plots import plot_timeline

            title = f"{modules}-module loop, complete run: {engine.describe()}"
            plot_timeline(engine.recorder, outputs.plot, title=title, events=script.events)
    return result


def _modes_seen(watch: Watch, seen: list[str]) -> None:
    for m in watch.modes:
        if m is not None and str(m) not in seen:
            seen.append(str(m))


def _side(engine: Engine) -> str | None:
    """The side the loop fell on: the first fallen class module 0 read."""
    column = engine.recorder.columns.index("m0_orientation")
    for row in engine.recorder.rows:
        value = str(row[column])
        if value.startswith("fallen-"):
            return value.removeprefix("fallen-")
    return None


def _stand_time(script: Script) -> float | None:
    pushed = next((t for t, label in script.events if label.startswith("push")), None)
    stood = script.watch.stood
    if pushed is None or stood is None:
        return None
    return stood - pushed
