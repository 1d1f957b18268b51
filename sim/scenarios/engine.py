"""The scenario engine: a world, a loop, any automaton on every module, sensors, recording.

An `Engine` hosts one `protocol.automaton.Automaton` -- a single layer or a
`protocol.automaton.Stack` -- on every module through `sim.bridge.Bridge`, and runs it:

- **Rates.** The physics steps at ``rates.physics_hz``; every control period
  (``rates.control_hz``) the bridge delivers the messages that are due, each module is fed
  ``Sense(reading)`` of its own accelerometer (the raw vector, or its orientation class
  `protocol.orientation.Orientation`, per ``sensors.kind``), and every ``periods_per_tick``
  periods a ``Tick``. `Engine.mapping` (`sim.scenarios.timing.TickMapping`) says what a
  checker tick, its deadline D and its timeouts are in simulated seconds; `Engine.describe`
  is the line a run prints.
- **Effects.** ``Actuate(joints)`` drives that module's joints; ``Send`` leaves by a face and
  arrives at whatever face is docked to it (`sim.model.Loop.neighbour`: every docked face)
  after ``network.latency``, or is lost (undocked, or with probability ``network.loss``);
  ``Note("mode", m)`` and ``Note("step", s)`` fill the module's mode and step columns of the
  trajectory, and every note is kept in ``bridge.notes``.
- **Hosts.** With a ``host`` (`sim.host.ProgramHost`), the automaton's ``Actuate`` effects no
  longer drive the joints directly: after each control step the host is given every module's
  raw accelerometer vector and returns every module's joint targets (the module program's
  mode decides who drives: the gait, the recovery ramps, or a hold).
- **Connectors** that break above a load (`sim.connectors.Connector.break_force`) are checked
  after every physics step and undock; the bridge then loses messages across them.
- **Bodies.** ``build(world)`` assembles something other than the closed loop of
  `sim.model.build_loop` (a snake whose ends are free: `sim.chain.build_chain`).
- **Events.** `Engine.at` schedules a callback at a simulated time (a push, a remote
  command: ``engine.at(5.0, lambda e: e.bridge.command(0, "TURN", e.world.time))``).
- **Recording.** A trajectory CSV and its messages (`sim.trajectory`), a JSON summary, a
  GIF/MP4 (`sim.record`) and a timeline plot (`sim.plots`), as ``config.record`` asks.

`sim.scenarios.recover` starts the loop flat (``ScenarioConfig(stance="left")``) and hosts the
module program with ``sensors=SensorConfig(kind="orientation")`` and a `sim.host.ProgramHost`;
`sim.scenarios.roll` is the rolling scenario on it.

Examples
--------
>>> from sim.controllers import Hold
>>> config = ScenarioConfig(seconds=0.5, sensors=SensorConfig(kind="orientation"))
>>> with Engine(config, Hold((30.0, 90.0, 30.0))) as engine:
...     stats = engine.run()
...     engine.orientations[0], len(engine.recorder.rows)
(<Orientation.UPRIGHT: 'upright'>, 11)
"""

from __future__ import annotations

import heapq
import json
import math
import os
import time
from collections.abc import Callable, Hashable, Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from types import TracebackType
from typing import Any, Protocol

import pybullet as pb

from protocol.automaton import Automaton
from sim.accelerometer import Accelerometer
from sim.bridge import Bridge
from sim.controllers import Angles
from sim.display import display_available
from sim.model import Loop, build_loop
from sim.orientation import SteadyFall, classify
from sim.record import Camera, VideoRecorder, can_write_mp4
from sim.scenarios.config import ScenarioConfig, ScenarioError, SensorConfig
from sim.scenarios.timing import TickMapping
from sim.trajectory import TrajectoryRecorder
from sim.world import Vec3, World

__all__ = ["Engine", "JointHost", "RunStats", "camera_for", "display_available"]


class JointHost(Protocol):
    """Decides every module's joint targets after each control step (`sim.host.ProgramHost`)."""

    def control(
        self, now: float, bridge: Bridge[Any], vectors: Sequence[tuple[float, float, float]]
    ) -> Sequence[Angles | None]: ...


def camera_for(modules: int, layout_k: float, *, width: int = 400, height: int = 300) -> Camera:
    """A side camera far enough back to frame a loop of ``modules`` (diameter ~ n 2k / pi)."""
    diameter = modules * 2 * layout_k / math.pi + layout_k
    fov = 50.0
    distance = 1.25 * (diameter / 2) / math.tan(math.radians(fov / 2)) + layout_k
    return Camera(width=width, height=height, distance=distance, pitch=-12.0, fov=fov)


@dataclass(frozen=True, slots=True)
class RunStats:
    """What the engine measured of a run, besides the trajectory."""

    seconds: float
    wall: float
    """Wall-clock seconds spent in physics and control (rendering and recording excluded)."""
    program_wall: float = 0.0
    """Of ``wall``, the seconds spent in the bridge (the automata) and the host."""
    closure_error_start: float = 0.0
    closure_error_max: float = 0.0
    """Largest gap between docked faces at any sample, m."""
    block_gap_min: float = 0.0
    """Smallest gap between the FRONT and BACK block of any module at any sample, m
    (negative: they overlap)."""
    slip_speed: float = 0.0
    """Mean over the samples of the loop's contact-point slip (`sim.model.Loop.slip`), m/s."""

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return self.seconds / self.wall if self.wall > 0 else math.inf


def _vector(reading: Iterable[float]) -> Vec3:
    """A sensor's reading (a numpy vector) as the plain ``(x, y, z)`` that ``Sense`` carries."""
    x, y, z = (float(v) for v in reading)
    return (x, y, z)


@dataclass(order=True)
class _Event:
    time: float
    order: int
    action: Callable[[Engine], None] = field(compare=False)


class Engine:
    """One run of ``automaton`` on every module of a loop, as ``config`` says."""

    def __init__(
        self,
        config: ScenarioConfig,
        automaton: Automaton[Any],
        *,
        angles: Sequence[Angles] | None = None,
        timeouts: Mapping[str, int] | None = None,
        host: JointHost | None = None,
        memo: int = 0,
        break_force: float | None = None,
        build: Callable[[World], Loop] | None = None,
    ) -> None:
        self.config, self.timeouts = config, dict(timeouts or {})
        if config.gui and not display_available():
            shown = os.environ.get("DISPLAY") or "not set"
            raise ScenarioError(
                f"--gui needs a display and no X server answers (DISPLAY {shown}); use --record"
            )
        video = config.record.video
        if video is not None and video.suffix.lower() == ".mp4" and not can_write_mp4():
            raise ScenarioError("MP4 needs the imageio-ffmpeg package; record a .gif instead")
        for path in config.record.paths():
            path.parent.mkdir(parents=True, exist_ok=True)
        rates, network = config.rates, config.network
        self.mapping = TickMapping(
            rates.control_hz, network.latency, rates.periods_per_tick, rates.physics_hz
        )
        self.world = World(config.world_settings, gui=config.gui)
        try:
            # ``build`` assembles something else than a closed loop (a snake: `sim.chain`)
            self.loop: Loop = (
                build(self.world)
                if build is not None
                else build_loop(
                    self.world,
                    config.modules,
                    angles=None if angles is None else list(angles),
                    params=config.params,
                    on=config.stance,
                )
            )
        except BaseException:
            self.world.close()
            raise
        self.bridge: Bridge[Any] = Bridge(
            automaton,
            config.modules,
            neighbour=self.loop.neighbour,
            latency=network.latency,
            seed=config.seed,
            loss=network.loss,
            loss_layers=network.loss_layers,
            memo=memo,
        )
        self.host = host
        self.breaks: list[tuple[float, Any]] = []
        """Connectors that broke: (time, the connector's two ends)."""
        if break_force is not None:
            self.loop.set_break_force(break_force)
        self._breakable = break_force is not None
        self.sensors = [self._sensor(i, config.sensors) for i in range(config.modules)]
        hold = config.sensors.fallen_hold
        self._steady = [SteadyFall(hold) for _ in range(config.modules)] if hold > 0 else None
        self.orientations: list[Hashable] = [None] * config.modules
        self.driven: list[Angles | None] = [None] * config.modules
        self.recorder = TrajectoryRecorder(self.loop, self.bridge)
        k = self.loop.layout.geometry.k
        self.camera = camera_for(config.modules, k)
        self.video = (
            VideoRecorder(self.camera, fps=config.record.fps)
            if config.record.video is not None
            else None
        )
        self._events: list[_Event] = []
        self._watchers: list[Callable[[Engine], None]] = []
        self._before_steps: list[Callable[[Engine], None]] = []
        self._stopped = False
        self._program_wall = 0.0
        self._closure_start = self.loop.closure_error()
        self._closure_max = self._closure_start
        self._gap_min = math.inf
        self._slips: list[float] = []

    def _sensor(self, i: int, sensors: SensorConfig) -> Accelerometer:
        return self.loop.modules[i].sensor(
            noise_std=sensors.noise_std,
            seed=self.config.seed * 1009 + i,
            tau=sensors.tau,
            dynamic=sensors.dynamic,
        )

    # -- scheduling -----------------------------------------------------------------------------
    def at(self, when: float, action: Callable[[Engine], None]) -> None:
        """Call ``action(engine)`` at the first physics step at or after ``when`` seconds."""
        heapq.heappush(self._events, _Event(when, len(self._events), action))

    def watch(self, action: Callable[[Engine], None]) -> None:
        """Call ``action(engine)`` after every control step (a scenario that reacts to what
        happens: a command once the loop has stood up, say)."""
        self._watchers.append(action)

    def before_step(self, action: Callable[[Engine], None]) -> None:
        """Call ``action(engine)`` before every physics step (forces that last one step:
        `sim.compliance.ConnectorSprings`)."""
        self._before_steps.append(action)

    def stop(self) -> None:
        """End the run after the current physics step (before ``config.seconds``)."""
        self._stopped = True

    def restart(self, module: int) -> None:
        """``module`` reboots now: the bridge feeds it ``Start`` (its automaton's state is
        reset, messages in flight stay) and the host forgets what it drove."""
        self.bridge.restart(module, self.world.time)
        forget = getattr(self.host, "restart", None)
        if callable(forget):
            forget(module)

    def broadcast(self, cmd: Hashable) -> None:
        """A remote command to every module now (the paper's remote control)."""
        for module in range(self.config.modules):
            self.bridge.command(module, cmd, self.world.time)

    def describe(self) -> str:
        """The tick mapping in force, with the automaton's named timeouts."""
        return self.mapping.describe(self.timeouts)

    # -- the loop -------------------------------------------------------------------------------
    def run(self, *, write: bool = True) -> RunStats:
        """Simulate ``config.seconds`` and return the stats; write the outputs unless
        ``write`` is false (a scenario that adds to the summary calls `Engine.write`)."""
        world, rates = self.world, self.config.rates
        per_control = rates.physics_steps_per_control
        per_sample = max(1, round(rates.physics_hz / rates.sample_hz))
        self.bridge.start(world.time)
        if self.host is None:
            self._apply_joints()
        self._sample()
        spent, began, control = 0.0, time.perf_counter(), 0
        for step in range(round(self.config.seconds * rates.physics_hz)):
            start = time.perf_counter()
            while self._events and self._events[0].time <= world.time + 1e-9:
                heapq.heappop(self._events).action(self)
            if step % per_control == 0:
                self._control(tick=control % rates.periods_per_tick == 0)
                control += 1
                for watcher in self._watchers:
                    watcher(self)
            for before in self._before_steps:
                before(self)
            world.step()
            if self._breakable:
                for ends in self.loop.break_overloaded():
                    self.breaks.append((world.time, ends))
            spent += time.perf_counter() - start
            if (step + 1) % per_sample == 0:
                self._sample()
                if world.gui:  # a window is for watching: keep to real time
                    time.sleep(max(0.0, world.time - (time.perf_counter() - began)))
            if self._stopped:
                break
        slip = sum(self._slips) / len(self._slips) if self._slips else 0.0
        stats = RunStats(
            world.time,
            spent,
            self._program_wall,
            self._closure_start,
            self._closure_max,
            self._gap_min,
            slip,
        )
        if write:
            self.write(stats)
        return stats

    def readings(self) -> list[Vec3]:
        """Every module's accelerometer vector now (each sensor is read once per control step:
        its acceleration term is a finite difference since the last reading)."""
        return [_vector(s.read()) for s in self.sensors]

    def _control(self, *, tick: bool) -> None:
        sensors = self.config.sensors
        vectors = self.readings()
        classes = [classify(v, sensors.thresholds) for v in vectors]
        if self._steady is not None:
            now = self.world.time
            classes = [steady(now, o) for steady, o in zip(self._steady, classes, strict=True)]
        self.orientations = list(classes)
        fed: list[Hashable] | None = None
        if sensors.kind == "vector":
            fed = list(vectors)
        elif sensors.kind == "orientation":
            fed = list(self.orientations)
        began = time.perf_counter()
        self.bridge.control_step(self.world.time, fed, tick=tick)
        if self.host is not None:
            targets = self.host.control(self.world.time, self.bridge, vectors)
            self._program_wall += time.perf_counter() - began
            self._drive(targets)
            return
        self._program_wall += time.perf_counter() - began
        self._apply_joints()

    def _drive(self, targets: Sequence[Angles | None]) -> None:
        for i, joints in enumerate(targets):
            if joints is not None and joints != self.driven[i]:
                self.loop.modules[i].drive(joints)
                self.driven[i] = joints

    def _apply_joints(self) -> None:
        """Drive every module whose automaton actuated new joint targets."""
        for i, joints in enumerate(self.bridge.joints):
            if joints is not None and joints != self.driven[i]:
                self.loop.modules[i].drive(joints)
                self.driven[i] = joints

    def _sample(self) -> None:
        self.recorder.sample(self.world.time, self.driven, self.orientations)
        self._closure_max = max(self._closure_max, self.loop.closure_error())
        self._gap_min = min([self._gap_min] + [m.block_gap() for m in self.loop.modules])
        slip, load = self.loop.slip()
        if load > 0.0:
            self._slips.append(slip)
        centre = self.recorder.centres[-1]
        target: Vec3 = (centre[0], centre[1], max(centre[2], 0.1))
        if self.video is not None:
            self.video.maybe_capture(self.world, target)
        if self.world.gui:
            cam = self.camera
            pb.resetDebugVisualizerCamera(
                cam.distance, cam.yaw, cam.pitch, target, physicsClientId=self.world.client
            )

    # -- outputs --------------------------------------------------------------------------------
    def summary(self, stats: RunStats) -> dict[str, Any]:
        """The engine's part of the JSON summary (a scenario adds its own measures)."""
        c = self.config
        return {
            "modules": c.modules,
            "seconds": c.seconds,
            "seed": c.seed,
            "stance": c.stance,
            "automaton": self.bridge.automaton.name,
            "rates": asdict(c.rates),
            "network": asdict(c.network),
            "sensors": {k: v for k, v in asdict(c.sensors).items() if k != "thresholds"},
            "ticks": {
                "tick_seconds": self.mapping.tick_seconds,
                "deadline": self.mapping.deadline,
                "timeouts_seconds": {k: self.mapping.seconds(v) for k, v in self.timeouts.items()},
                "describe": self.describe(),
            },
            "messages": {
                "sent": self.bridge.sent,
                "delivered": self.bridge.delivered,
                "lost": self.bridge.lost,
            },
            "orientations": [str(o) for o in self.orientations],
            "modes": [None if m is None else str(m) for m in self.recorder.modes[-1]],
            "real_time_factor": round(stats.real_time_factor, 3),
            "closure_error_max": stats.closure_error_max,
            "block_gap_min": stats.block_gap_min,
            "slip_speed": stats.slip_speed,
        }

    def write(self, stats: RunStats, extra: Mapping[str, Any] | None = None) -> None:
        """Write every output ``config.record`` names (the summary merged with ``extra``)."""
        record = self.config.record
        if record.trajectory is not None:
            self.recorder.write_csv(record.trajectory)
        if record.video is not None and self.video is not None:
            self.video.save(record.video)
        if record.plot is not None:
            from sim.plots import plot_timeline

            plot_timeline(self.recorder, record.plot, title=self.describe())
        if record.summary is not None:
            data = self.summary(stats) | dict(extra or {})
            record.summary.write_text(json.dumps(data, indent=2, default=str) + "\n")

    # -- lifetime -------------------------------------------------------------------------------
    def close(self) -> None:
        """Disconnect the world."""
        self.world.close()

    def __enter__(self) -> Engine:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        self.close()
