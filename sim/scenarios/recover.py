"""Scenario: a loop lying flat stands itself up by the module program, then rolls away.

``run(config, outputs)`` is what ``rolltrack sim recover`` and the tests call: a
`sim.scenarios.configs.RecoverConfig` (the loop, its side, the plan, the leader: what decides
the numbers) and the `sim.scenarios.configs.Outputs` to write. The loop starts flat
on the floor on its LEFT or RIGHT faces (`sim.layout.Stance`), at the regular polygon, every
module powered up at once and running `protocol.controller.program` -- the code the checker
verifies -- through `sim.bridge.Bridge`, with the tick mapping of `sim.scenarios.timing`
(30 Hz control, 10 ms infrared hops: D = 1). The program detects the loop (AC probes on six
ports, NOTALOOP), learns its size (Itai-Rodeh), elects a leader, sees from every module's
accelerometer that the loop lies flat and on which side, runs the hop-counted sequence of that
side's plan (`sim.scenarios.program`), and, once the leader's ``Done`` has gone round, every
module switches to ROLL and the reactive gait takes the joints (`sim.host`).

**Success** means, within the time bound: the loop stood (every module in a moving mode, the
axle within 20° of horizontal) and then rolled a module length (2k) from where it stood. The
bound is stated with every run: `STARTUP_BOUND` for detection, size and election, plus the
sequence on the program's own schedule (steps x (N D + settle) ticks), plus `ROLL_BOUND`.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

from protocol.orientation import Side
from sim.scenarios.config import NetworkConfig, ScenarioConfig, ScenarioError
from sim.scenarios.configs import Outputs, RecoverConfig
from sim.scenarios.engine import Engine, RunStats
from sim.scenarios.hosted import (
    STAND_TILT_DEG,
    Watch,
    hosted_engine,
    program_sensors,
    summary_numbers,
    tracking_error,
)
from sim.scenarios.program import ProgramSetup, program_setup

__all__ = [
    "FLAT_TILT_DEG",
    "FPS",
    "ROLL_BOUND",
    "STARTUP_BOUND",
    "TOPPLE_HOLD",
    "Outputs",
    "RecoverConfig",
    "RecoverResult",
    "ScenarioError",
    "run",
]

STARTUP_BOUND = 5.0
"""Seconds allowed for loop detection, ring size and election before the first step (every
run measured so far started its sequence 1.5 s in: 45 ticks)."""
ROLL_BOUND = 5.0
"""Seconds allowed, after the sequence, for the announcement to go round, the loop to stand
and to roll a module length (the gait rolls at over 0.5 m/s, `sim.scenarios.roll`)."""
AFTER_ROLLED = 1.0
"""A run that succeeded goes on this long (simulated seconds), then stops."""
FLAT_TILT_DEG = 80.0
"""The axle this far from horizontal or more: the loop lies on its side (90: flat)."""
TOPPLE_HOLD = 0.5
"""Seconds the loop must stay on its side after standing for `toppled` to count it."""
FPS = 20.0
"""Frames of the video per simulated second, unless `Outputs.fps` says."""


@dataclass(frozen=True, slots=True)
class RecoverResult:
    """What one recovery run measured (times in simulated seconds from power-up)."""

    modules: int
    side: str
    table: str
    seed: int
    leader: int | None
    """The module that led: told by the oracle, or elected (None if none was)."""
    elected: bool
    one_table: bool
    torque: float
    success: bool
    recovery_started: float | None
    """The leader's first step."""
    terminated: float | None
    """The leader's ``recovery-terminated`` note."""
    time_to_stand: float | None
    time_to_roll: float | None
    bound: float
    seconds: float
    steps: int
    step_seconds: float
    sequence_seconds: float
    """The sequence on the program's schedule: steps x (N D + settle) ticks."""
    settle: int
    ramp_seconds: float
    tracking_error: float
    """Largest target-minus-angle of any joint during recovery, degrees."""
    overlaps: int
    """Recovery targets that came before the previous ramp had arrived (0: settle suffices)."""
    closure_error_max: float
    final_tilt: float
    """The loop's axle from horizontal at the end, degrees (90: lying flat)."""
    toppled: float | None
    """When the loop, its axle once within `STAND_TILT_DEG` of horizontal, first lay on its
    side again (axle over `FLAT_TILT_DEG` for `TOPPLE_HOLD` seconds); None if it never did.
    A loop that topples is seen fallen by the program, which recovers it again, so the tilt
    at the end alone does not say whether it ever stood."""
    final_modes: tuple[str, ...]
    mismatches: int
    idle_relapses: int
    """Times a module went back to IDLE (its loop detection lost the loop)."""
    messages_lost: int
    connectors_broken: int
    real_time_factor: float
    program_share: float
    """Of the wall-clock time of physics and control, the share of the program and host."""
    ticks: str
    schedule: str

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return summary_numbers(asdict(self))

    def render(self) -> str:
        """A short table for people."""

        def at(t: float | None) -> str:
            return "never" if t is None else f"{t:.2f} s"

        who = "none elected" if self.leader is None else f"module {self.leader}"
        rows = [
            ("loop", f"{self.modules} modules, flat on its {self.side.upper()} faces"),
            ("table", f"{self.table}{' (LEFT table from both sides)' if self.one_table else ''}"),
            ("leader", f"{who} ({'elected' if self.elected else 'oracle'})"),
            ("joints", f"{self.torque:g} N m"),
            ("schedule", self.schedule),
            ("first step", at(self.recovery_started)),
            ("terminated", at(self.terminated)),
            ("stood", at(self.time_to_stand)),
            ("rolled 2k", at(self.time_to_roll)),
            ("bound", f"{self.bound:.1f} s"),
            ("result", "recovered and rolling" if self.success else "FAILED"),
            ("final tilt", f"{self.final_tilt:.1f}° (axle from horizontal)"),
            ("toppled", at(self.toppled)),
            ("tracking", f"{self.tracking_error:.1f}° worst joint lag, {self.overlaps} overlaps"),
            ("loop closure", f"{self.closure_error_max * 1000:.2f} mm max"),
            ("real-time factor", f"{self.real_time_factor:.1f}x, program {self.program_share:.0%}"),
            ("ticks", self.ticks),
        ]
        width = max(len(k) for k, _ in rows)
        return "\n".join(f"{k.ljust(width)}  {v}" for k, v in rows)


def run(
    config: RecoverConfig,
    outputs: Outputs | None = None,
    *,
    gui: bool = False,
    loss: float = 0.0,
    loss_layers: tuple[str, ...] = (),
    break_force: float | None = None,
    watchers: Sequence[Callable[[Engine, Watch], None]] = (),
    bound: float | None = None,
    stop_when_rolled: bool = True,
) -> RecoverResult:
    """Lay the loop of ``config`` flat on its side and let the module program stand it up,
    writing ``outputs``; ``gui`` opens pybullet's window.

    ``config.leader`` makes that module the leader through the checker's oracle (None: the
    program elects one); ``config.seconds`` is the time bound and the run's length. The faults
    of `sim.scenarios.faults` come in by the keywords: ``loss``, the probability that a message
    (of ``loss_layers`` only, if given) is lost; ``break_force``, the load (N) above which a
    connector breaks; ``watchers``, each called after every control step with the engine and
    the `Watch` (a restart, say); ``bound``, the time bound and run length instead of
    ``config.seconds`` or the stated one; ``stop_when_rolled`` false leaves stopping after the
    roll to a watcher (a fault still to come). The summary records ``config`` (a
    `FaultsConfig`, then).
    """
    outputs = outputs or Outputs()
    setup = program_setup(
        config.modules,
        config.table,
        params=config.params,
        leader=config.leader,
        torque=config.torque,
        share=config.share,
        one_table=config.one_table,
        **config.changes,
    )
    if bound is None:
        bound = config.seconds if config.seconds is not None else time_bound(setup)
    scenario = ScenarioConfig(
        modules=config.modules,
        seconds=bound,
        seed=config.seed,
        stance=config.side,
        sensors=program_sensors(config.fallen_hold),
        network=NetworkConfig(loss=loss, loss_layers=loss_layers),
        record=outputs.record_config(FPS),
        params=replace(config.params, torque=setup.torque),
        gui=gui,
    )
    engine, host = hosted_engine(
        scenario, setup, gait=config.gait, leader=config.leader, break_force=break_force
    )
    with engine:
        watch = Watch(setup, module_length=2 * engine.loop.layout.geometry.k)
        engine.watch(watch)
        for extra in watchers:
            engine.watch(_bound(extra, watch))
        if stop_when_rolled:
            engine.watch(lambda e: _stop_after_rolling(e, watch))
        stats = engine.run(write=False)
        overlaps = host.overlaps
        result = _result(
            engine,
            stats,
            setup,
            watch,
            side=config.side,
            leader=config.leader,
            bound=bound,
            overlaps=overlaps,
        )
        engine.write(
            stats,
            {
                "recover": result.to_json(),
                "program": setup.config.as_dict(),
                "config": config.to_mapping(),
            },
        )
    return result


def time_bound(setup: ProgramSetup) -> float:
    """The stated bound: start-up, the sequence on its schedule, then standing and rolling."""
    return STARTUP_BOUND + setup.recovery_seconds + ROLL_BOUND


def _bound(action: Callable[[Engine, Watch], None], watch: Watch) -> Callable[[Engine], None]:
    return lambda engine: action(engine, watch)


def _stop_after_rolling(engine: Engine, watch: Watch) -> None:
    if watch.rolled is not None and engine.world.time >= watch.rolled + AFTER_ROLLED:
        engine.stop()


def _result(
    engine: Engine,
    stats: RunStats,
    setup: ProgramSetup,
    watch: Watch,
    *,
    side: str,
    leader: int | None,
    bound: float,
    overlaps: int,
) -> RecoverResult:
    recorder = engine.recorder
    tick = setup.mapping.tick_seconds
    success = (
        watch.stood is not None
        and watch.rolled is not None
        and watch.rolled <= bound
        and recorder.tilts[-1] <= 45.0
    )
    return RecoverResult(
        modules=setup.modules,
        side=side,
        table=setup.table,
        seed=engine.config.seed,
        leader=leader if leader is not None else watch.leader,
        elected=leader is None,
        one_table=setup.plans[Side.LEFT] is setup.plans[Side.RIGHT],
        torque=setup.torque,
        success=success,
        recovery_started=watch.recovery_started,
        terminated=watch.terminated,
        time_to_stand=watch.stood,
        time_to_roll=watch.rolled,
        bound=bound,
        seconds=stats.seconds,
        steps=setup.steps,
        step_seconds=setup.step_ticks * tick,
        sequence_seconds=setup.recovery_seconds,
        settle=int(setup.config.settle),
        ramp_seconds=setup.duration,
        tracking_error=tracking_error(recorder),
        overlaps=overlaps,
        closure_error_max=stats.closure_error_max,
        final_tilt=recorder.tilts[-1],
        toppled=toppled(recorder.times, recorder.tilts),
        final_modes=tuple(str(m) for m in watch.modes),
        mismatches=watch.mismatches,
        idle_relapses=watch.relapses,
        messages_lost=engine.bridge.lost_in_flight,
        connectors_broken=len(engine.breaks),
        real_time_factor=stats.real_time_factor,
        program_share=stats.program_wall / stats.wall if stats.wall > 0 else 0.0,
        ticks=engine.describe(),
        schedule=setup.describe(),
    )


def toppled(
    times: Sequence[float], tilts: Sequence[float], *, hold: float = TOPPLE_HOLD
) -> float | None:
    """When the tilt, having been within `STAND_TILT_DEG`, went over `FLAT_TILT_DEG` and
    stayed there for ``hold`` seconds (the start of that stretch; None if it never did). A
    loop folded on end into a block one module deep has no well-defined plane, and its axle
    estimate can flip for a sample or two: that is not a topple.

    >>> toppled([0, 1, 2, 3], [90.0, 10.0, 85.0, 90.0], hold=1.0)
    2
    >>> toppled([0, 1, 2, 3], [90.0, 10.0, 85.0, 10.0], hold=1.0) is None
    True
    >>> toppled([0, 1], [90.0, 30.0]) is None
    True
    """
    upright = False
    since: float | None = None
    for when, tilt in zip(times, tilts, strict=True):
        if upright and tilt > FLAT_TILT_DEG:
            since = when if since is None else since
            if when - since >= hold:
                return since
        else:
            since = None
        upright = upright or tilt <= STAND_TILT_DEG
    return None


def write_json(result: RecoverResult, path: Path) -> Path:
    """The result as JSON at ``path``."""
    path.write_text(json.dumps(result.to_json(), indent=2) + "\n")
    return path


def demo_outputs(out: Path, *, fps: float = 8.0) -> list[Path]:
    """The demo step: a 6-module loop flat on its LEFT side stands up by the program and rolls
    away (MP4 if imageio-ffmpeg is there, else GIF), its timeline (PNG) and JSON."""
    from sim.record import can_write_mp4

    video = out / ("recover_6.mp4" if can_write_mp4() else "recover_6.gif")
    plot, summary = out / "recover_6_timeline.png", out / "recover_6.json"
    run(RecoverConfig(), Outputs(record=video, plot=plot, summary=summary, fps=fps))
    return [video, plot, summary]
