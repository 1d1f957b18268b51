"""Scenario: a closed loop of SuperBot modules rolls by the reactive gait, and is measured.

``run(config, outputs)`` is what ``rolltrack sim roll``, the demo, the benchmark and the tests
call: a `RollConfig` (the loop, its gait and its sensors: what decides the numbers; defined in
`sim.scenarios.configs`, with every scenario's) and a `RollOutputs` (the files to write), both
frozen and validated on construction. It is one
scenario of `sim.scenarios.engine`: every module runs its own `sim.controllers.ReactiveGait`
hosted by `sim.bridge.Bridge` at the control rate, reading only its own accelerometer: no ids,
no messages (paper, Sections 5 and 7.2).

Examples
--------
>>> config = RollConfig(modules=8, gait="nearest")
>>> config.tip_angle, config.scenario().rates.control_hz
(105.0, 30.0)
>>> RollConfig(push=math.inf)
Traceback (most recent call last):
...
sim.scenarios.config.ScenarioError: push must be finite, got inf
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from protocol.automaton import Automaton
from sim.controllers import Angles, Hold, ReactiveGait
from sim.layout import superbot_layout
from sim.record import Trajectory, plot_positions
from sim.scenarios.config import RecordConfig, ScenarioError
from sim.scenarios.configs import RollConfig
from sim.scenarios.engine import Engine, RunStats
from sim.trajectory import TrajectoryRecorder

__all__ = [
    "PAPER_SPEED",
    "Result",
    "RollConfig",
    "RollOutputs",
    "ScenarioError",
    "demo_outputs",
    "run",
]

PAPER_SPEED = 0.35
"""The rolling speed of the paper's 6-module hardware loop, m/s (Section 7.1)."""

UPRIGHT_TILT_DEG = 45.0
"""The loop counts as upright while its axle stays within this angle of horizontal."""

PUSH_AT = 1.0
"""When the sideways push of `RollConfig.push` comes, simulated seconds."""


@dataclass(frozen=True, slots=True)
class Result:
    """What one rolling run measured (distances in m, speeds in m/s, angles in degrees)."""

    modules: int
    seconds: float
    seed: int
    gait: str
    theta: float
    distance: float
    """Net ground distance of the loop centre from start to end."""
    mean_speed: float
    """``distance / seconds``, start-up included."""
    steady_speed: float
    """Ground speed over the second half of the run."""
    direction: int
    """+1 if the loop rolled towards +x, -1 towards -x, 0 if it barely moved."""
    heading_drift: float
    """Angle between the net displacement and the loop's initial rolling axis (x)."""
    upright: bool
    max_tilt: float
    """Largest angle of the loop's axle from horizontal during the run."""
    closure_error_start: float
    """Largest gap between docked faces after assembly."""
    closure_error_max: float
    """Largest gap between docked faces at any sample of the run."""
    block_gap_min: float
    """Smallest gap between the two blocks of any module at any sample (< 0: overlap)."""
    slip_speed: float
    """Mean horizontal speed of the loop at its ground contacts (0: rolling without slip)."""
    real_time_factor: float
    """Simulated seconds per wall-clock second (physics and control; rendering excluded)."""
    control_hz: float
    physics_hz: float
    ticks: str
    """The tick mapping in force (`sim.scenarios.timing.TickMapping.describe`)."""

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return {k: (round(v, 6) if isinstance(v, float) else v) for k, v in asdict(self).items()}

    def render(self) -> str:
        """A short table for people."""
        rows = [
            ("modules", f"{self.modules}"),
            ("gait", f"{self.gait} (θ = {self.theta:g}°)"),
            (
                "simulated",
                f"{self.seconds:g} s at {self.physics_hz:g} Hz physics, "
                f"{self.control_hz:g} Hz control",
            ),
            ("distance", f"{self.distance:.3f} m ({'+x' if self.direction > 0 else '-x'})"),
            ("mean speed", f"{self.mean_speed:.3f} m/s (paper hardware, 6 modules: 0.35 m/s)"),
            ("steady speed", f"{self.steady_speed:.3f} m/s (second half)"),
            ("heading drift", f"{self.heading_drift:.2f}°"),
            ("upright", f"{'yes' if self.upright else 'no'} (max axle tilt {self.max_tilt:.1f}°)"),
            (
                "loop closure",
                f"{self.closure_error_start * 1000:.3f} mm at start, "
                f"{self.closure_error_max * 1000:.3f} mm max",
            ),
            ("module blocks", f"{self.block_gap_min * 1000:.2f} mm apart at the closest"),
            ("slip", f"{self.slip_speed:.3f} m/s at the ground contacts (mean)"),
            ("real-time factor", f"{self.real_time_factor:.1f}x"),
            ("ticks", self.ticks),
        ]
        width = max(len(k) for k, _ in rows)
        return "\n".join(f"{k.ljust(width)}  {v}" for k, v in rows)


@dataclass(frozen=True, slots=True)
class RollOutputs:
    """What a rolling run writes; ``None`` writes nothing of that kind.

    Construction checks the paths as `RecordConfig` does (suffixes, folders, no two outputs
    the same file) and raises `ScenarioError`.
    """

    record: Path | None = None
    """A GIF or MP4 of the run."""
    csv: Path | None = None
    """The trajectory (`sim.trajectory`), its messages beside it."""
    plot: Path | None = None
    """The timeline (`sim.plots`): modes, height, heading, speed."""
    summary: Path | None = None
    """The JSON summary: the engine's, the result under ``roll``, the `RollConfig` under
    ``config`` (`RollConfig.to_mapping`)."""
    positions: Path | None = None
    """A position-over-time PNG, the paper's speed drawn for reference."""

    def __post_init__(self) -> None:
        self.record_config()

    def record_config(self) -> RecordConfig:
        """The engine's recording of these outputs (all but ``positions``)."""
        return RecordConfig(
            trajectory=self.csv, summary=self.summary, video=self.record, plot=self.plot
        )


def run(config: RollConfig, outputs: RollOutputs | None = None, *, gui: bool = False) -> Result:
    """Roll the loop ``config`` describes for ``config.seconds`` of simulated time, measure it,
    and write ``outputs``; ``gui`` opens pybullet's window (it needs a display)."""
    outputs = outputs or RollOutputs()
    scenario = config.scenario(outputs.record_config(), gui=gui)
    if outputs.positions is not None:
        outputs.positions.parent.mkdir(parents=True, exist_ok=True)
    theta = config.tip_angle
    mapping = config.mapping()
    layout = superbot_layout()
    automaton: Automaton[Angles | None] = (
        ReactiveGait(mapping, label=config.gait)
        if config.controller
        else Hold(layout.regular_angles(config.modules))
    )
    label = config.label
    with Engine(scenario, automaton) as engine:
        if config.push:
            push = config.push
            engine.at(PUSH_AT, lambda e: _push(e, push))
        stats = engine.run(write=False)
        result = _result(engine, stats, gait=label, theta=theta)
        engine.write(stats, {"roll": result.to_json(), "config": config.to_mapping()})
    if outputs.positions is not None:
        reference = (PAPER_SPEED, f"paper's hardware, 6 modules: {PAPER_SPEED} m/s")
        title = f"{config.modules}-module loop, {label} gait, θ = {theta:g}°"
        plot_positions(
            _positions(engine.recorder), outputs.positions, title=title, reference=reference
        )
    return result


def _push(engine: Engine, impulse: float) -> None:
    """The sideways impulse, as a force on every module's FRONT block for one step."""
    loop, world = engine.loop, engine.world
    force = impulse / (len(loop) * world.time_step)
    for module in loop.modules:
        world.apply_force(module.body, (0.0, force, 0.0))


def _positions(recorder: TrajectoryRecorder) -> Trajectory:
    trajectory = Trajectory()
    for t, centre in zip(recorder.times, recorder.centres, strict=True):
        trajectory.append(t, centre, [])
    return trajectory


def _result(engine: Engine, stats: RunStats, *, gait: str, theta: float) -> Result:
    recorder, config = engine.recorder, engine.config
    xyz = recorder.centre_array()
    times = recorder.times
    move = xyz[-1, :2] - xyz[0, :2]
    half = xyz[-1, :2] - xyz[len(xyz) // 2, :2]
    span = times[-1] - times[len(xyz) // 2]
    dx, dy = float(move[0]), float(move[1])
    max_tilt = max(recorder.tilts)
    return Result(
        modules=config.modules,
        seconds=config.seconds,
        seed=config.seed,
        gait=gait,
        theta=theta,
        distance=math.hypot(dx, dy),
        mean_speed=math.hypot(dx, dy) / config.seconds,
        steady_speed=float(np.linalg.norm(half)) / span if span > 0 else 0.0,
        direction=0 if abs(dx) < 0.05 else (1 if dx > 0 else -1),
        heading_drift=math.degrees(math.atan2(dy, abs(dx))) if abs(dx) >= 0.05 else 0.0,
        upright=max_tilt <= UPRIGHT_TILT_DEG,
        max_tilt=max_tilt,
        closure_error_start=stats.closure_error_start,
        closure_error_max=stats.closure_error_max,
        block_gap_min=stats.block_gap_min,
        slip_speed=stats.slip_speed,
        real_time_factor=stats.real_time_factor,
        control_hz=config.rates.control_hz,
        physics_hz=config.rates.physics_hz,
        ticks=engine.describe(),
    )


def demo_outputs(out: Path, *, modules: int = 6, seconds: float = 8.0) -> list[Path]:
    """The demo step: a loop rolling (GIF), its position over time (PNG), CSV and JSON."""
    stem = out / f"roll_{modules}"
    gif, png, table = (
        stem.with_suffix(".gif"),
        stem.with_name(f"{stem.name}_position.png"),
        (stem.with_suffix(".csv")),
    )
    result = run(
        RollConfig(modules=modules, seconds=seconds),
        RollOutputs(record=gif, positions=png, csv=table),
    )
    summary = stem.with_suffix(".json")
    summary.write_text(json.dumps(result.to_json(), indent=2) + "\n")
    return [gif, png, table, summary]
