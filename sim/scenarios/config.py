"""The engine's configuration of a run: rates, sensors, network, recording (frozen dataclasses).

The CLI, the Python API, the tests and the benchmarks all build the same `ScenarioConfig` (a
scenario builds it from its own configuration, what a user sets: `sim.scenarios.configs`); each
part validates itself on construction and raises `ScenarioError` with a one-line reason, which
the CLI reports as a bad-input error (exit code 2). Nothing here loads pybullet.

Examples
--------
>>> config = ScenarioConfig(modules=8, rates=Rates(control_hz=40.0))
>>> config.rates.physics_steps_per_control, config.network.latency
(6, 0.01)
>>> Rates(control_hz=500.0)
Traceback (most recent call last):
...
sim.scenarios.config.ScenarioError: the control rate must be in (0, 240] Hz, got 500.0
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Literal

from protocol.config import ConfigError
from protocol.network import Network
from sim.orientation import OrientationThresholds
from sim.params import ModuleParams, PhysicsSettings
from sim.scenarios.timing import TickMapping

if TYPE_CHECKING:  # sim.layout loads scipy's rotations: not for every command's flags
    from sim.layout import Stance

__all__ = [
    "MAX_MODULES",
    "MAX_SECONDS",
    "NetworkConfig",
    "Rates",
    "RecordConfig",
    "ScenarioConfig",
    "ScenarioError",
    "SensorConfig",
    "SensorKind",
]

SensorKind = Literal["vector", "orientation", "none"]
"""What a module's ``Sense`` carries: the raw accelerometer vector (module frame, m/s^2),
its orientation class (`protocol.orientation.Orientation`), or nothing at all."""


MAX_MODULES = 40
"""The largest loop a scenario builds (a 14-module loop runs 5x real time)."""

MAX_SECONDS = 3600.0
"""The longest simulated run, s (an hour is minutes of computing)."""


class ScenarioError(ConfigError):
    """Bad options for a scenario (odd module count, non-positive duration, ...): a
    `protocol.config.ConfigError`, as the scenarios' typed configurations raise it."""


@dataclass(frozen=True, slots=True)
class Rates:
    """Physics, control and sampling rates, Hz, and how many control periods make a tick."""

    physics_hz: float = 240.0
    control_hz: float = 30.0
    """Each module is fed ``Sense`` (and delivered messages) once per control period."""
    sample_hz: float = 20.0
    """Rows of the trajectory per simulated second."""
    periods_per_tick: int = 1
    """``Tick`` comes every this many control periods (`sim.scenarios.timing.TickMapping`)."""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.physics_hz) and self.physics_hz > 0):
            raise ScenarioError(f"the physics rate must be positive, got {self.physics_hz}")
        if not 0 < self.control_hz <= self.physics_hz:
            raise ScenarioError(
                f"the control rate must be in (0, {self.physics_hz:g}] Hz, got {self.control_hz}"
            )
        if not 0 < self.sample_hz <= self.physics_hz:
            raise ScenarioError(f"the sample rate must be in (0, physics], got {self.sample_hz}")
        if self.periods_per_tick < 1:
            raise ScenarioError(f"periods per tick must be >= 1, got {self.periods_per_tick}")

    @property
    def physics_steps_per_control(self) -> int:
        """Physics steps in one control period (rounded: 240 / 30 = 8)."""
        return max(1, round(self.physics_hz / self.control_hz))

    @property
    def control_period(self) -> float:
        """Seconds between two control steps as actually run."""
        return self.physics_steps_per_control / self.physics_hz


@dataclass(frozen=True, slots=True)
class SensorConfig:
    """The emulated accelerometer of every module, and what it feeds the automaton."""

    kind: SensorKind = "vector"
    noise_std: float = 0.0
    """Gaussian noise per axis, m/s^2 (seeded per module)."""
    tau: float = 0.0
    """First-order low-pass time constant, s (0: raw readings)."""
    dynamic: bool = True
    """Include the module's own linear acceleration (False: an ideal inclinometer)."""
    thresholds: OrientationThresholds = field(default_factory=OrientationThresholds)
    fallen_hold: float = 0.0
    """Seconds a FALLEN class must be read at every control step before it is reported
    (`sim.orientation.SteadyFall`; 0: at once)."""

    def __post_init__(self) -> None:
        if not (self.noise_std >= 0 and math.isfinite(self.noise_std)):
            raise ScenarioError(f"sensor noise must be finite and >= 0, got {self.noise_std}")
        if not (self.tau >= 0 and math.isfinite(self.tau)):
            raise ScenarioError(f"the filter time constant must be >= 0, got {self.tau}")
        if not (self.fallen_hold >= 0 and math.isfinite(self.fallen_hold)):
            raise ScenarioError(f"the fallen hold must be >= 0 s, got {self.fallen_hold}")


@dataclass(frozen=True, slots=True)
class NetworkConfig:
    """The infrared links between docked faces: one-hop latency (s) and loss probability."""

    latency: float = 0.01
    loss: float = 0.0
    loss_layers: tuple[str, ...] = ()
    """Only the messages of these layers of a stack are lost (empty: every message)."""

    @classmethod
    def for_checker(cls, network: Network, rates: Rates, *, loss: float = 0.0) -> NetworkConfig:
        """The links the checker's ``network`` proved things about, at ``rates``.

        A timed network's deadline D becomes the largest latency that still delivers within
        D ticks (`sim.scenarios.timing.TickMapping.for_deadline`); an untimed one gets one
        control period. A lossy network needs ``loss > 0`` (the checker has no rate for it);
        a lossless one refuses it. Delivery is FIFO per link (one latency for all); the
        checker's unordered and duplicating channels are not emulated.

        >>> from protocol.network import Network
        >>> NetworkConfig.for_checker(Network.parse("deadline=2"), Rates()).latency
        0.06666666666666667
        """
        if network.duplicating or network.order.value != "fifo":
            raise ScenarioError("the simulated links are FIFO and never duplicate a message")
        if network.lossy != (loss > 0.0):
            raise ScenarioError("a lossy checker network needs --loss > 0, a lossless one --loss 0")
        deadline = network.deadline if network.deadline is not None else 1
        if deadline < 1:
            raise ScenarioError("a simulated link takes at least one control step (D >= 1)")
        mapping = TickMapping.for_deadline(
            deadline, control_hz=rates.control_hz, periods_per_tick=rates.periods_per_tick
        )
        return cls(latency=mapping.latency, loss=loss)

    def __post_init__(self) -> None:
        if not (self.latency >= 0 and math.isfinite(self.latency)):
            raise ScenarioError(f"the latency must be finite and >= 0 s, got {self.latency}")
        if not 0.0 <= self.loss <= 1.0:
            raise ScenarioError(f"the loss probability must be in [0, 1], got {self.loss}")


@dataclass(frozen=True, slots=True)
class RecordConfig:
    """What a run writes. ``None`` writes nothing of that kind."""

    trajectory: Path | None = None
    """CSV, one row per sample (`sim.trajectory`); its messages go beside it."""
    summary: Path | None = None
    """JSON summary of the run."""
    video: Path | None = None
    """GIF or MP4 from the tiny renderer."""
    plot: Path | None = None
    """PNG timeline: mode of each module, height, heading, speed."""
    fps: float = 20.0

    def __post_init__(self) -> None:
        video = self.video
        if video is not None and video.suffix.lower() not in (".gif", ".mp4"):
            raise ScenarioError(f"cannot record to {video.name!r}: use a .gif or .mp4 file")
        if self.plot is not None and self.plot.suffix.lower() not in (".png", ".svg", ".pdf"):
            raise ScenarioError(f"cannot plot to {self.plot.name!r}: use a .png, .svg or .pdf")
        if not self.fps > 0:
            raise ScenarioError(f"frames per second must be positive, got {self.fps}")
        self._check_paths()

    def _check_paths(self) -> None:
        """Every output writable and each its own file (`protocol.commands.guard`)."""
        if not self.paths():
            return  # nothing to write (and sim.trajectory, which loads pybullet, not needed)
        from protocol.commands.guard import OptionError, check_outputs
        from sim.trajectory import messages_path

        messages = None if self.trajectory is None else messages_path(self.trajectory)
        named = [
            ("the trajectory (--csv)", self.trajectory),
            ("its messages (beside --csv)", messages),
            ("the summary (--summary)", self.summary),
            ("the video (--record)", self.video),
            ("the timeline (--plot)", self.plot),
        ]
        try:
            check_outputs(named)
        except OptionError as err:
            raise ScenarioError(str(err)) from None

    def paths(self) -> list[Path]:
        """Every output path that is set."""
        chosen = (self.trajectory, self.summary, self.video, self.plot)
        return [p for p in chosen if p is not None]


@dataclass(frozen=True, slots=True)
class ScenarioConfig:
    """One run: the loop, how long, and the typed parts above."""

    modules: int = 6
    seconds: float = 20.0
    seed: int = 0
    stance: Stance = "module"
    rates: Rates = field(default_factory=Rates)
    sensors: SensorConfig = field(default_factory=SensorConfig)
    network: NetworkConfig = field(default_factory=NetworkConfig)
    record: RecordConfig = field(default_factory=RecordConfig)
    params: ModuleParams = field(default_factory=ModuleParams)
    physics: PhysicsSettings = field(default_factory=PhysicsSettings)
    """Solver settings; the time step is ``1 / rates.physics_hz`` (`world_settings`)."""
    gui: bool = False

    def __post_init__(self) -> None:
        if self.modules < 6 or self.modules % 2:
            raise ScenarioError(
                f"--modules must be even and at least 6 (Eqs 2-3), got {self.modules}"
            )
        if self.modules > MAX_MODULES:
            raise ScenarioError(
                f"--modules must be at most {MAX_MODULES} (pybullet steps 4 links a module: "
                f"beyond, a run is slower than real time), got {self.modules:,}"
            )
        if not (math.isfinite(self.seconds) and 0 < self.seconds <= MAX_SECONDS):
            raise ScenarioError(
                f"--seconds must be positive and at most {MAX_SECONDS:g} (an hour of "
                f"simulated time), got {self.seconds}"
            )
        if self.seed < 0:
            raise ScenarioError(f"--seed must be at least 0, got {self.seed}")
        from sim.layout import STANCES

        if self.stance not in STANCES:
            raise ScenarioError(f"unknown stance {self.stance!r} (stances: {', '.join(STANCES)})")

    @property
    def world_settings(self) -> PhysicsSettings:
        """The physics settings with the time step of ``rates.physics_hz`` (which wins)."""
        return replace(self.physics, time_step=1.0 / self.rates.physics_hz)
