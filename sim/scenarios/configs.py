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

from dataclasses import dataclass
from pathlib import Path

from sim.scenarios.config import (
    RecordConfig,
    ScenarioError,
)
from sim.scenarios.program_configs import (
    CompleteConfig,
    FaultsConfig,
    ProgramLoopConfig,
    RecoverConfig,
    SnakeConfig,
    TurnConfig,
)
from sim.scenarios.roll_config import RollConfig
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
    Lying,
    SimConfig,
    setting,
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
    "REBOOTS",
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
