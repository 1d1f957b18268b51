"""What a simulator run is, per scenario: typed configurations, validated, saved and re-run.

Each scenario of `sim.scenarios` runs from one frozen `protocol.config.Config` of this module:
`RollConfig` (``rolltrack sim roll``), `RecoverConfig`, `CompleteConfig`, `FaultsConfig`,
`SnakeConfig` and `TurnConfig`; the five that run the verified module program share
`ProgramLoopConfig` (the loop, the seed, the recovery plan, the joints' torque, fields of the
program's `protocol.controller.ControllerConfig`, the gait and the modules' parameters).
`SCENARIOS` names them. From one declaration per field (its default, help, bounds or choices,
and its flag):

- construction validates every field and the checks across fields (an odd loop, Table 3 for
  a loop other than six, a leader outside the loop, a gait that cannot run the loop at its
  tip angle) and raises one `ScenarioError` (a `protocol.config.ConfigError`) that names the
  field; the command line says its flag instead (`protocol.commands.options.flag_error`);
- ``rolltrack sim SCENARIO``'s flags are generated from it (`sim.commands`), no default
  repeated there;
- `Config.to_mapping` and `Config.from_mapping` are a run's JSON or TOML (the modules'
  parameters as a ``[params]`` table, the program's fields as ``[program]``): ``rolltrack sim
  SCENARIO --save-config run.toml`` writes it, ``--config run.toml`` runs it again, and every
  result's JSON (``--format json``, ``--summary``) records it under ``config``.

What a run writes (video, trajectory, timeline, summary) does not decide its numbers and is
not part of its configuration: `Outputs` (``sim.scenarios.roll.RollOutputs`` for ``roll``).
A scenario's configuration builds the engine's (`sim.scenarios.config.ScenarioConfig`: rates,
sensors, links, recording). Nothing here loads pybullet, so the command line builds its flags
and refuses bad input before the physics engine is imported.

Examples
--------
>>> config = RecoverConfig(modules=8, side="right", program={"timeout": 20})
>>> config.to_mapping()["program"], config.table_in_force
({'timeout': 20}, 'planned')
>>> RecoverConfig.from_mapping(config.to_mapping()) == config
True
>>> RecoverConfig(modules=8, table="printed")
Traceback (most recent call last):
...
sim.scenarios.config.ScenarioError: table printed: Table 3 is for 6 modules, got modules 8
>>> SnakeConfig(bend=45.0)
Traceback (most recent call last):
...
sim.scenarios.config.ScenarioError: bend must be in [0, 30] degrees, got 45.0
"""

from __future__ import annotations

import dataclasses
import math
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, Self

from kinematics.errors import KinematicsError
from kinematics.turning import GAMMA_LIMIT
from protocol.config import Config, ConfigError, Option
from sim.controllers import GaitMapping
from sim.gaits import DEFAULT_GAIT, GAITS, default_theta
from sim.host import TRACKING_SHARE
from sim.params import COMPLIANCES, DockTolerance, ModuleParams, PhysicsSettings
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

__all__ = [
    "BREAK_FORCE",
    "CURL_SECONDS",
    "FALLEN_HOLD",
    "FAULTS",
    "LOSS",
    "MAX_BEND",
    "MAX_CURL_SECONDS",
    "MAX_GAMMA",
    "MAX_PLANNED",
    "MAX_TURN_SECONDS",
    "SCENARIOS",
    "SIDES",
    "TABLES",
    "CompleteConfig",
    "FaultsConfig",
    "Lying",
    "Outputs",
    "ProgramLoopConfig",
    "RecoverConfig",
    "RollConfig",
    "ScenarioError",
    "SimConfig",
    "SnakeConfig",
    "TurnConfig",
    "setting",
]

MAX_PLANNED = 16
"""The largest loop `kinematics.planner` plans for (sizes without a committed plan are planned
on the fly, which takes seconds to minutes)."""
Lying = Literal["left", "right"]
"""The faces a loop or a snake lies on."""
SIDES: tuple[Lying, ...] = ("left", "right")
TABLES = ("printed", "repaired", "planned")
"""`kinematics.plan_files.TABLES`, here because that module loads the planner (a third of a
second, for every ``rolltrack`` command's flags); ``tests/sim/test_scenario_configs.py`` holds
them equal."""
FALLEN_HOLD = 0.25
"""Seconds a module must read the same FALLEN class before the program hears it. Landing
after a push, a module reads the other side for at most 2 control steps (67 ms) in a row (12
pushes measured, ``docs/findings.md``); the program's leader picks its table from the first
FALLEN reading it hears, so without the hold it can run the other side's table."""
FAULTS = ("break", "restart", "restart-leader", "loss-recovery", "loss")
"""The faults of `sim.scenarios.faults`."""
BREAK_FORCE = 600.0
"""N: above the 402 N of rolling, below the 824 N of the fold-up (measured)."""
LOSS = 0.05
"""The probability that a message is lost, in the lossy faults."""
MAX_BEND = 30.0
"""Largest starting bend of a snake's joint, degrees (beyond, a bent snake may lie on itself)."""
CURL_SECONDS = 2.0
"""Seconds the curl's ramp takes (15°/s for six modules: a tenth of the joints' top speed,
so the ends arrive slowly enough for a latch; `docs/findings.md` measures faster ones)."""
MAX_CURL_SECONDS = 60.0
"""The slowest curl a snake is told, seconds."""
MAX_GAMMA = GAMMA_LIMIT
"""|gamma| beyond this takes a roll joint at 90 +- gamma past SuperBot's [0, 180]."""
MAX_TURN_SECONDS = 600.0
"""Simulated seconds of turning a run may ask for (ten minutes: a loop circles in under one;
a 10-module run with springs is about real time)."""


@dataclass(frozen=True)
class _Range:
    """A number field's range, and the one sentence that refuses a value outside it."""

    low: float | None
    high: float | None
    above: float | None
    says: str

    def admits(self, value: float) -> bool:
        try:
            finite = math.isfinite(value)
        except OverflowError:  # an integer beyond any float
            finite = False
        return (
            finite
            and (self.low is None or value >= self.low)
            and (self.above is None or value > self.above)
            and (self.high is None or value <= self.high)
        )

    def refusal(self, name: str, value: float) -> str:
        if self.says:
            return self.says.format(value=value, low=self.low, high=self.high)
        parts = []
        if self.above is not None:
            parts.append("positive" if self.above == 0 else f"above {self.above:g}")
        if self.low is not None:
            parts.append(f"at least {self.low:g}")
        if self.high is not None:
            parts.append(f"at most {self.high:g}")
        return f"{name} must be {' and '.join(parts or ['finite'])}, got {value}"


def setting(
    default: Any,
    help: str,
    *,
    low: float | None = None,
    high: float | None = None,
    above: float | None = None,
    says: str = "",
    why: str = "",
    choices: tuple[str, ...] = (),
    flag: str | None = None,
    short: str | None = None,
    metavar: str | None = None,
    cli: bool = True,
) -> Any:
    """A field of a `SimConfig`: `protocol.config.option`, and for a number an open lower
    bound ``above`` and ``says``, the sentence (formatted with ``value``, ``low``, ``high``)
    that refuses a value out of range, or not finite, instead of the generic ones."""
    meta = Option(
        help,
        low=low,
        high=high,
        why=why,
        choices=choices,
        flag=flag,
        short=short,
        metavar=metavar,
        cli=cli,
    )
    data: dict[str, Any] = {"option": meta}
    if says or above is not None:
        data["range"] = _Range(low, high, above, says)
    return dataclasses.field(default=default, metadata=data)


@dataclass(frozen=True, kw_only=True)
class SimConfig(Config):
    """Base of the scenarios' configurations: `protocol.config.Config`, raising
    `ScenarioError`, with fields that hold a frozen dataclass (``params``) or a mapping
    (``program``), read from and written as tables."""

    def __post_init__(self) -> None:
        try:
            for name, (kind, _, _) in self.fields().items():
                value = getattr(self, name)
                if isinstance(value, Mapping) and dataclasses.is_dataclass(kind):
                    object.__setattr__(self, name, _table(name, value, kind))
                elif isinstance(value, Mapping):
                    object.__setattr__(self, name, dict(value))  # a copy: the caller's may change
            for f in dataclasses.fields(self):
                limits: _Range | None = f.metadata.get("range")
                value = getattr(self, f.name)
                number = isinstance(value, int | float) and not isinstance(value, bool)
                if limits is not None and number and not limits.admits(value):
                    raise ScenarioError(limits.refusal(f.name, value))
            super().__post_init__()
        except ScenarioError:
            raise
        except ConfigError as err:
            raise ScenarioError(str(err)) from None

    @classmethod
    def fields(cls) -> dict[str, tuple[type, bool, Option]]:
        """`Config.fields`, a mapping's type (``Mapping[str, int]``) as its container."""
        out = {}
        for name, (kind, optional, meta) in super().fields().items():
            origin = typing.get_origin(kind)
            out[name] = (origin if isinstance(origin, type) else kind, optional, meta)
        return out

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], *, where: str = "") -> Self:
        """`Config.from_mapping`, raising `ScenarioError`."""
        try:
            return super().from_mapping(data, where=where)
        except ScenarioError:
            raise
        except ConfigError as err:
            raise ScenarioError(str(err)) from None

    def to_mapping(self) -> dict[str, Any]:
        """`Config.to_mapping`, a dataclass or mapping field as a table."""
        return {name: _plain(value) for name, value in super().to_mapping().items()}


def _table(name: str, value: Mapping[str, Any], kind: type) -> Any:
    """The dataclass ``kind`` that the table ``value`` of field ``name`` describes."""
    known = [f.name for f in dataclasses.fields(kind)]
    for key in value:
        if key not in known:
            raise ScenarioError(f"{name}: unknown field {key!r} (fields: {', '.join(known)})")
    try:
        return kind(**value)
    except (TypeError, ValueError) as err:
        raise ScenarioError(f"{name}: {err}") from None


def _plain(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    return value


def _even_loop(modules: int, note: str = "") -> None:
    if modules < 6 or modules % 2:
        raise ScenarioError(f"modules must be even and at least 6{note}, got {modules}")


# -- roll ---------------------------------------------------------------------------------------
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
        _even_loop(self.modules, " (Eqs 2-3)")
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


# -- the module program -------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class ProgramLoopConfig(SimConfig):
    """What every scenario running the verified module program takes: the loop, the seed,
    the recovery plan, the joints, fields of the program, the gait and the modules.

    ``table`` and ``torque`` left at None take what the loop needs
    (`sim.scenarios.program.program_setup`): Table 3 repaired for six modules and the planned
    sequence otherwise; 6 N m, or the plan's worst holding torque with a margin. A
    ``program`` field that breaks a bound the program's configuration derives is refused when
    the run starts (`protocol.controller.ControllerError`, naming the field).
    """

    modules: int = setting(
        6,
        "modules in the loop: even, 6..16",
        high=MAX_PLANNED,
        says="modules {value} is more than the planner plans ({high})",
        short="-n",
        metavar="N",
    )
    seed: int = setting(
        0,
        "seed of the program's coin flips (and of what the scenario draws: when TURN comes, "
        "a snake's bend)",
        low=0,
        metavar="K",
    )
    table: str | None = setting(
        None,
        "recovery plan: Table 3 printed or repaired (6 modules), or planned "
        "(default: repaired for 6, planned otherwise)",
        choices=TABLES,
    )
    torque: float | None = setting(
        None,
        "joint torque, N m (default: 6 N m, or what the plan needs)",
        above=0,
        says="torque must be positive and finite, got {value}",
        metavar="NM",
    )
    program: Mapping[str, int | bool] | None = setting(
        None,
        "fields of the module program's ControllerConfig (integers or true/false), e.g. "
        "timeout = 20",
        cli=False,
    )
    gait: str = setting(
        DEFAULT_GAIT,
        "the gait every module rolls by once the loop rolls",
        choices=tuple(GAITS),
        cli=False,
    )
    fallen_hold: float = setting(
        FALLEN_HOLD,
        "seconds a FALLEN class must be read before the program hears it (0: at once)",
        low=0,
        cli=False,
    )
    params: ModuleParams = setting(  # noqa: RUF009 (a frozen dataclass: immutable)
        ModuleParams(),
        "the modules' physical parameters (their torque: see torque)",
        cli=False,
    )

    def validate(self) -> None:
        _even_loop(self.modules)
        if self.table in ("printed", "repaired") and self.modules != 6:
            raise ScenarioError(
                f"table {self.table}: Table 3 is for 6 modules, got modules {self.modules}"
            )
        for name, value in (self.program or {}).items():
            if not (isinstance(name, str) and name.isidentifier()):
                raise ScenarioError(f"program: a field is a name, got {name!r}")
            if not isinstance(value, int):  # a bool is an int
                raise ScenarioError(f"program {name} needs an integer or true/false, got {value!r}")

    @property
    def table_in_force(self) -> str:
        """``table``, or the loop's default (`sim.scenarios.program.default_table`)."""
        return self.table or ("repaired" if self.modules == 6 else "planned")

    @property
    def changes(self) -> dict[str, Any]:
        """The program's fields ``program`` sets (none: empty)."""
        return dict(self.program or {})


@dataclass(frozen=True, kw_only=True)
class RecoverConfig(ProgramLoopConfig):
    """A loop lying flat stands itself up by the module program (`sim.scenarios.recover`)."""

    side: Literal["left", "right"] = setting("left", "the faces it lies on", choices=SIDES)
    leader: int | None = setting(
        None,
        "make module I the leader through the checker's oracle (default: elected)",
        metavar="I",
    )
    one_table: bool = setting(
        False, "run the LEFT table from both sides (the paper prints one table)"
    )
    seconds: float | None = setting(
        None,
        "time bound, s, and the run's length (default: the stated bound)",
        above=0,
        says="seconds must be positive, got {value}",
        metavar="S",
    )
    share: float = setting(
        TRACKING_SHARE, "share of the joints' top speed a ramp asks for", above=0, high=1, cli=False
    )

    def validate(self) -> None:
        super().validate()
        if self.leader is not None and not 0 <= self.leader < self.modules:
            raise ScenarioError(f"leader must be a module 0..{self.modules - 1}, got {self.leader}")


@dataclass(frozen=True, kw_only=True)
class FaultsConfig(RecoverConfig):
    """A recovery with one fault, judged against the checker (`sim.scenarios.faults`)."""

    fault: str | None = setting(None, "the fault to inject", choices=FAULTS, cli=False)
    loss: float = setting(
        LOSS,
        "loss probability of the lossy faults",
        low=0,
        high=1,
        says="loss must be a probability in [0, 1], got {value}",
        metavar="P",
    )
    break_force: float = setting(
        BREAK_FORCE,
        "connector break load of the break fault, N",
        above=0,
        says="break_force must be positive and finite, got {value}",
        metavar="N",
    )

    def validate(self) -> None:
        super().validate()
        if self.fault is None:
            raise ScenarioError(f"fault needs a value: one of {', '.join(FAULTS)}")


@dataclass(frozen=True, kw_only=True)
class CompleteConfig(ProgramLoopConfig):
    """Roll, knocked flat, stand up, roll, TURN, ROLL in one run (`sim.scenarios.complete`)."""

    impulse: float | None = setting(
        None,
        "the push that knocks the loop flat, N s (default: 5 N s for six modules, in "
        "proportion to the loop's mass for others)",
        above=0,
        cli=False,
    )


@dataclass(frozen=True, kw_only=True)
class SnakeConfig(ProgramLoopConfig):
    """A snake on its side curls into a loop, stands up and rolls (`sim.scenarios.snake`)."""

    side: Literal["left", "right"] = setting("left", "the faces it lies on", choices=SIDES)
    bend: float = setting(
        0.0,
        f"start with every pitch and yaw bent by up to DEG (seeded, 0..{MAX_BEND:g})",
        low=0,
        high=MAX_BEND,
        says="bend must be in [0, {high:g}] degrees, got {value}",
        metavar="DEG",
    )
    curl_seconds: float = setting(
        CURL_SECONDS,
        "seconds the curl's ramp takes",
        above=0,
        high=MAX_CURL_SECONDS,
        says="curl_seconds must be in (0, {high:g}], got {value}",
        metavar="S",
    )
    curl_into: int | None = setting(
        None,
        "the loop size the curl is told (default: the snake's own)",
        low=3,
        high=MAX_MODULES,
        says="curl_into, the curl's loop size, must be in 3..{high:g}, got {value}",
        cli=False,
    )
    seconds: float | None = setting(
        None,
        "time bound, s, and the run's length (default: the stated bound)",
        above=0,
        says="seconds must be positive, got {value}",
        metavar="S",
    )
    capture: DockTolerance | None = setting(  # noqa: RUF009 (a frozen dataclass: immutable)
        None,
        "how close the free ends must come to latch (default: sim.chain.CAPTURE)",
        cli=False,
    )


@dataclass(frozen=True, kw_only=True)
class TurnConfig(ProgramLoopConfig):
    """The loop rolls, gets TURN and turns by the roll twist (`sim.scenarios.turn`)."""

    gamma: float = setting(
        10.0,
        "the roll twist, degrees",
        low=-MAX_GAMMA,
        high=MAX_GAMMA,
        says="gamma must be within +-{high:g} degrees (a roll joint stays in [0, 180]), "
        "got {value}",
        metavar="G",
    )
    counter_balance: bool = setting(
        True,
        "twist the diagonal pair n/2+1, n/2+2 the other way, as the paper does",
        cli=False,
    )
    weak_motors: bool = setting(
        False, "halve the joint torque in TURN (section 7.1; the share is a guess)", cli=False
    )
    connectors: str = setting(
        "rigid",
        "rigid (pybullet's fixed constraint) or springs: soft 5000 N/m, 50 N m/rad; softer "
        "a quarter of it (sim.compliance; guesses)",
        choices=tuple(COMPLIANCES),
    )
    seconds: float = setting(
        8.0,
        "simulated seconds of turning",
        above=0,
        high=MAX_TURN_SECONDS,
        says="seconds must be positive and at most {high:g}, got {value}",
        metavar="S",
    )
    switch_at_landing: bool = setting(
        True,
        "a command switches the gait only at a landing (false: the paper's program, which "
        "switches even mid-fall)",
        cli=False,
    )
    command_at: float | None = setting(
        None,
        "send TURN at this simulated time, s (default: a second after every module rolls, "
        "plus up to half a second drawn from the seed)",
        low=0,
        cli=False,
    )

    def validate(self) -> None:
        super().validate()
        if "switch_at_landing" in (self.program or {}):
            raise ScenarioError(
                "program switch_at_landing: set the field switch_at_landing instead"
            )


@dataclass(frozen=True, slots=True)
class Outputs:
    """What a run of the module program writes; None writes nothing of that kind.

    Construction checks the paths as `RecordConfig` does (suffixes, folders, no two outputs
    the same file) and raises `ScenarioError`.
    """

    record: Path | None = None
    """A GIF or MP4 of the run."""
    csv: Path | None = None
    """The trajectory (`sim.trajectory`), its messages beside it."""
    plot: Path | None = None
    """The timeline (`sim.plots`): the mode of each module, height, heading, speed."""
    summary: Path | None = None
    """The JSON summary: the engine's, the result, and the configuration under ``config``."""
    fps: float | None = None
    """Frames of the video per simulated second (None: the scenario's own)."""

    def __post_init__(self) -> None:
        self.record_config(1.0)  # the paths and `fps`, checked

    def record_config(self, fps: float, *, plot: bool = True) -> RecordConfig:
        """The engine's recording of these outputs, at ``fps`` unless `fps` is set (the
        timeline left to the scenario when not ``plot``)."""
        return RecordConfig(
            trajectory=self.csv,
            summary=self.summary,
            video=self.record,
            plot=self.plot if plot else None,
            fps=fps if self.fps is None else self.fps,
        )


SCENARIOS: dict[str, type[SimConfig]] = {
    "roll": RollConfig,
    "recover": RecoverConfig,
    "complete": CompleteConfig,
    "faults": FaultsConfig,
    "snake": SnakeConfig,
    "turn": TurnConfig,
}
"""Each scenario of ``rolltrack sim`` and its configuration."""
