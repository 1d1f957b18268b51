"""The configurations of the scenarios that run the verified module program.

`ProgramLoopConfig` (the loop, the seed, the recovery plan, the joints' torque, fields of the
program's `protocol.controller.ControllerConfig`, the gait and the modules' parameters) and
from it `RecoverConfig`, `FaultsConfig`, `CompleteConfig`, `SnakeConfig` and `TurnConfig`;
gathered in `sim.scenarios.configs`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

from sim.gaits import DEFAULT_GAIT, GAITS
from sim.host import TRACKING_SHARE
from sim.params import COMPLIANCES, DockTolerance, ModuleParams
from sim.scenarios.config import (
    MAX_MODULES,
    ScenarioError,
)
from sim.scenarios.sim_config import (
    BREAK_FORCE,
    CURL_SECONDS,
    FALLEN_HOLD,
    FAULTS,
    LOSS,
    MAX_BEND,
    MAX_CURL_SECONDS,
    MAX_GAMMA,
    MAX_PLANNED,
    MAX_TURN_SECONDS,
    REBOOTS,
    SIDES,
    TABLES,
    SimConfig,
    even_loop,
    setting,
)

__all__ = [
    "CompleteConfig",
    "FaultsConfig",
    "ProgramLoopConfig",
    "RecoverConfig",
    "SnakeConfig",
    "TurnConfig",
]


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
        even_loop(self.modules)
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
    at: float | None = setting(
        None,
        "restart, restart-leader: the reboot comes at this simulated time, s, within the "
        "run (default: when the leader starts step 10)",
        low=0,
        says="at must be a simulated time of at least 0 s, got {value}",
        metavar="S",
    )
    seconds: float | None = setting(
        None,
        "time bound, s, and the run's length (default: twice the stated bound of the "
        "recovery; break: the stated bound)",
        above=0,
        says="seconds must be positive, got {value}",
        metavar="S",
    )
    victim: int | None = setting(
        None,
        "restart: module I reboots (default: the module two hops after the leader)",
        flag="--victim",
        short="--module",
        metavar="I",
    )

    def validate(self) -> None:
        super().validate()
        if self.fault is None:
            raise ScenarioError(f"fault needs a value: one of {', '.join(FAULTS)}")
        if self.at is not None and self.fault not in REBOOTS:
            raise ScenarioError(f"at is for {' and '.join(REBOOTS)}, not the fault {self.fault}")
        if self.at is not None and self.seconds is not None and self.at >= self.seconds:
            raise ScenarioError(
                f"at {self.at:g} s is outside the run, which ends at {self.seconds:g} s (`seconds`)"
            )
        if self.victim is not None and self.fault != "restart":
            raise ScenarioError(
                f"victim is for restart (restart-leader reboots the leader), not {self.fault}"
            )
        if self.victim is not None and not 0 <= self.victim < self.modules:
            raise ScenarioError(f"victim must be a module 0..{self.modules - 1}, got {self.victim}")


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
