"""`RollConfig`: what a ``rolltrack sim roll`` run is (the loop, its gait, its sensors).

Gathered with the other scenarios' configurations in `sim.scenarios.configs`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from kinematics.errors import KinematicsError
from sim.controllers import GaitMapping
from sim.gaits import DEFAULT_GAIT, GAITS, default_theta
from sim.params import ModuleParams, PhysicsSettings
from sim.scenarios.config import (
    MAX_MODULES,
    MAX_SECONDS,
    NetworkConfig,
    Rates,
    RecordConfig,
    ScenarioConfig,
    ScenarioError,
    SensorConfig,
)
from sim.scenarios.sim_config import (
    SimConfig,
    even_loop,
    setting,
)

__all__ = [
    "RollConfig",
]

_ENGINE = {f.name: f.default for f in dataclasses.fields(ScenarioConfig)}
_RATES, _SENSORS, _LINKS = Rates(), SensorConfig(), NetworkConfig()
"""The defaults of the engine's parts a `RollConfig` feeds, read from them (defined there)."""


@dataclass(frozen=True, kw_only=True)
class RollConfig(SimConfig):
    """One rolling run (`sim.scenarios.roll`): the loop, its gait, its sensors and links.

    A field left out takes the default of the engine's part it feeds (`ScenarioConfig`,
    `Rates`, `SensorConfig`, `NetworkConfig`, `sim.gaits`), so a default is defined once.
    Beyond each field's own range, construction refuses an odd loop, a control rate above the
    physics rate and a gait that has no mapping for the loop at `tip_angle`.
    """

    modules: int = setting(
        _ENGINE["modules"],
        "modules in the loop: even, >= 6",
        high=MAX_MODULES,
        why="pybullet steps 4 links a module: beyond, a run is slower than real time",
        short="-n",
        metavar="N",
    )
    seconds: float = setting(
        _ENGINE["seconds"],
        "simulated time",
        above=0,
        high=MAX_SECONDS,
        says="seconds must be positive and at most {high:g} (an hour of simulated time), "
        "got {value}",
        metavar="S",
    )
    seed: int = setting(_ENGINE["seed"], "noise and sampling seed", low=0, metavar="K")
    theta: float | None = setting(
        None,
        "tip angle θ of Eqs 2-3, degrees (default: 30 below the regular polygon's)",
        metavar="DEG",
    )
    noise_std: float = setting(
        _SENSORS.noise_std,
        "accelerometer noise, m/s^2 (seeded Gaussian, every axis)",
        low=0,
        flag="--noise",
        metavar="SD",
    )
    gait: str = setting(
        DEFAULT_GAIT,
        "reading of the index rule (it also picks the rest pose): corner (default), "
        "left-on-side (literal), leading-on-side, nearest",
        choices=tuple(GAITS),
    )
    push: float = setting(
        0.0,
        "sideways impulse at 1 s, N s, shared by the modules (0: none), to test that "
        "'stayed upright' means something",
        metavar="NS",
    )
    controller: bool = setting(
        True, "run the gait; false holds the regular polygon (the benchmark's baseline)", cli=False
    )
    control_hz: float = setting(
        _RATES.control_hz,
        "control rate, Hz (the physics rate is 1 / physics.time_step)",
        above=0,
        cli=False,
    )
    filter_tau: float = setting(
        _SENSORS.tau,
        "low-pass time constant of each reading, s (0: raw, as the paper maps accelerometer "
        "values directly)",
        low=0,
        cli=False,
    )
    inclinometer: bool = setting(
        not _SENSORS.dynamic,
        "read gravity alone (an ideal orientation sensor), to measure what the "
        "accelerometer's dynamics cost",
        cli=False,
    )
    latency: float = setting(
        _LINKS.latency,
        "one-hop latency of the links, s (the gait sends no messages)",
        low=0,
        cli=False,
    )
    loss: float = setting(
        _LINKS.loss, "probability that a message is lost", low=0, high=1, cli=False
    )
    params: ModuleParams = setting(  # noqa: RUF009 (a frozen dataclass: immutable)
        ModuleParams(), "the modules' physical parameters", cli=False
    )
    physics: PhysicsSettings = setting(  # noqa: RUF009 (a frozen dataclass: immutable)
        PhysicsSettings(),
        "solver settings; the physics rate is 1 / physics.time_step",
        cli=False,
    )

    def validate(self) -> None:
        even_loop(self.modules, " (Eqs 2-3)")
        step = self.physics.time_step
        if not (isinstance(step, int | float) and math.isfinite(step) and step > 0):
            raise ScenarioError(f"physics: time_step must be positive, got {step!r}")
        if self.control_hz > 1.0 / step:
            raise ScenarioError(
                f"control_hz must be at most the physics rate, {1.0 / step:g} Hz, "
                f"got {self.control_hz:g}"
            )
        self.scenario()  # the engine's parts check what is left
        self.mapping()

    @property
    def tip_angle(self) -> float:
        """θ in force, degrees: ``theta``, or the default of this loop size."""
        return default_theta(self.modules) if self.theta is None else self.theta

    @property
    def label(self) -> str:
        """What the loop runs: the gait's name, or ``hold``."""
        return self.gait if self.controller else "hold"

    def scenario(self, record: RecordConfig | None = None, *, gui: bool = False) -> ScenarioConfig:
        """The engine's configuration of this run, writing ``record``."""
        return ScenarioConfig(
            modules=self.modules,
            seconds=self.seconds,
            seed=self.seed,
            stance=GAITS[self.gait].stance,
            rates=Rates(physics_hz=1.0 / self.physics.time_step, control_hz=self.control_hz),
            sensors=SensorConfig(
                kind="vector",
                noise_std=self.noise_std,
                tau=self.filter_tau,
                dynamic=not self.inclinometer,
            ),
            network=NetworkConfig(latency=self.latency, loss=self.loss),
            record=record or RecordConfig(),
            params=self.params,
            physics=self.physics,
            gui=gui,
        )

    def mapping(self) -> GaitMapping:
        """The gait's mapping for this loop at `tip_angle` (`ScenarioError`, naming ``theta``
        when it was given and ``modules`` otherwise, if it has none)."""
        from sim.layout import superbot_layout  # scipy's rotations: not for every command's flags

        theta = self.tip_angle
        try:
            return GAITS[self.gait].build(self.modules, theta, superbot_layout())
        except KinematicsError as err:
            named = f"theta {theta:g}" if self.theta is not None else f"modules {self.modules}"
            raise ScenarioError(
                f"{named}: the {self.gait} gait cannot run {self.modules} modules at "
                f"θ = {theta:g}° (at most {_largest_loop(self.gait)} at the default θ): {err}"
            ) from None


def _largest_loop(gait: str) -> int:
    """The largest loop ``gait`` can run at the default θ of each size."""
    from sim.layout import superbot_layout

    largest = 6
    for n in range(6, MAX_MODULES + 1, 2):
        try:
            GAITS[gait].build(n, default_theta(n), superbot_layout())
        except KinematicsError:
            continue
        largest = n
    return largest
