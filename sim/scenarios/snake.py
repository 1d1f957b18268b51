"""Scenario: a snake lying on its side curls into a loop, which stands itself up and rolls away.

Section 7.3 of the paper. ``run(config, outputs)`` is what ``rolltrack sim snake`` and the
tests call (a `sim.scenarios.configs.SnakeConfig`, and the `sim.scenarios.configs.Outputs` to
write).
A chain of ``modules`` lies on its LEFT or RIGHT faces (`sim.chain.build_chain`), straight or
with every pitch and yaw bent by up to ``bend`` degrees (seeded), every module powered up at
once and running `protocol.controller.program` -- the code the checker verifies -- through
`sim.bridge.Bridge`, as `sim.scenarios.recover` does. At power-up the remote broadcasts
`sim.curl.Curl` (N): every module, IDLE because it is not in a loop, curls its pitch and yaw to
the regular N-gon's (`sim.curl.CurlHost`); the free end faces latch once within the capture
range (`sim.chain.EndSeeker`, `sim.chain.CAPTURE`). Then, with nothing else told: AC hears
probes across the new connector, NOTALOOP falls silent and declares the loop, ring size learns
N, election picks a leader, every module reads FALLEN (the loop lies on its side), the modes
go IDLE -> RECOVERY, the hop-counted sequence stands the loop up and the gait rolls it away.
`sim.scenarios.phases` times each phase.

**Success**: the ends docked, the loop stood and then rolled a module length (2k) from where
it stood, within the bound (`recover.time_bound` plus the curl's ramp and `CURL_SLACK`), and
at the end every module is in a moving mode and the loop's axle within 45° of horizontal.
"""

from __future__ import annotations

import math
import random
from dataclasses import replace
from pathlib import Path

from protocol.automaton import Note
from sim.chain import CAPTURE, STRAIGHT, EndSeeker, build_chain
from sim.connectors import DockTolerance
from sim.controllers import Angles
from sim.curl import Curl, CurlHost
from sim.gaits import GAITS, default_theta
from sim.layout import superbot_layout
from sim.record import Camera, VideoRecorder
from sim.scenarios.config import ScenarioConfig
from sim.scenarios.configs import CURL_SECONDS, MAX_BEND, Outputs, SnakeConfig
from sim.scenarios.engine import Engine
from sim.scenarios.hosted import MEMO, Watch, program_sensors
from sim.scenarios.phases import PHASES, Phases, durations
from sim.scenarios.program import ProgramSetup, program_setup
from sim.scenarios.recover import time_bound
from sim.scenarios.snake_result import SnakeResult

__all__ = [
    "CURL_SECONDS",
    "CURL_SLACK",
    "FPS",
    "MAX_BEND",
    "Outputs",
    "SnakeConfig",
    "SnakeResult",
    "run",
    "snake_camera",
    "start_pose",
]

CURL_SLACK = 3.0
"""Seconds allowed, beyond the curl's ramp, for the ends to latch and AC to hear them."""
FPS = 20.0
"""Frames of the video per simulated second, unless `Outputs.fps` says."""
AFTER_ROLLED = 1.0
"""A run that succeeded goes on this long (simulated seconds), then stops."""


def start_pose(modules: int, bend: float, seed: int) -> list[Angles]:
    """Every module's starting joints: straight, each pitch and yaw bent by a seeded uniform
    amount in ``[-bend, bend]`` degrees."""
    if bend == 0:
        return [STRAIGHT] * modules
    rng = random.Random(seed * 7919 + modules)
    return [(rng.uniform(-bend, bend), 90.0, rng.uniform(-bend, bend)) for _ in range(modules)]


def snake_camera(modules: int, k: float, *, width: int = 320, height: int = 240) -> Camera:
    """A camera above and to the side that frames a straight snake of ``modules`` (2kn)."""
    fov = 50.0
    distance = 0.5 * modules * 2 * k / math.tan(math.radians(fov / 2)) + k
    return Camera(width=width, height=height, distance=distance, yaw=30.0, pitch=-40.0, fov=fov)


def run(config: SnakeConfig, outputs: Outputs | None = None, *, gui: bool = False) -> SnakeResult:
    """Lay the snake of ``config`` on its side, tell it to curl into ``config.curl_into``
    (default: its own size) and let the module program close, stand and roll it (module
    docstring), writing ``outputs``."""
    outputs = outputs or Outputs()
    modules, side = config.modules, config.side
    capture = config.capture or CAPTURE
    setup = program_setup(
        modules, config.table, params=config.params, torque=config.torque, **config.changes
    )
    curl_seconds = config.curl_seconds
    bound = config.seconds if config.seconds is not None else snake_bound(setup, curl_seconds)
    start = start_pose(modules, config.bend, config.seed)
    fps = FPS if outputs.fps is None else outputs.fps
    scenario = ScenarioConfig(
        modules=modules,
        seconds=bound,
        seed=config.seed,
        stance=side,
        sensors=program_sensors(config.fallen_hold),
        record=outputs.record_config(fps),
        params=replace(config.params, torque=setup.torque),
        gui=gui,
    )
    layout = superbot_layout()
    gait = GAITS[config.gait].build(modules, default_theta(modules), layout)
    host = CurlHost(setup.stack, start, gait=gait, duration=setup.duration, seconds=curl_seconds)
    engine = Engine(
        scenario,
        setup.stack,
        timeouts=setup.timeouts(),
        host=host,
        memo=MEMO,
        build=lambda w: build_chain(w, modules, angles=start, params=scenario.params, side=side),
    )
    with engine:
        k = layout.geometry.k
        if engine.video is not None:
            engine.video = VideoRecorder(snake_camera(modules, k), fps=fps)
        seeker, phases = EndSeeker(capture), Phases(setup.stack)
        watch = Watch(setup, module_length=2 * k)
        cmd = Curl(config.curl_into or modules)
        engine.at(0.0, lambda e: _broadcast_curl(e, host, cmd))
        engine.watch(lambda e: _seek(e, seeker, phases))
        engine.watch(watch)
        engine.watch(lambda e: phases(e.world.time, e.bridge.states, e.bridge.notes))
        engine.watch(lambda e: _stop_after_rolling(e, watch))
        stats = engine.run(write=False)
        events = phases.events(watch.stood, watch.rolled)
        tilt = engine.recorder.tilts[-1]
        rolling = all(m is not None and m.moving for m in watch.modes)  # at the end
        success = bool(seeker.docked) and watch.rolled is not None and watch.rolled <= bound
        success = success and rolling and tilt <= 45.0
        result = SnakeResult(
            modules=modules,
            side=side,
            bend=config.bend,
            seed=config.seed,
            table=setup.table,
            torque=setup.torque,
            curl_into=cmd.modules,
            curl_seconds=curl_seconds,
            capture=_capture_text(capture),
            success=success,
            closed=bool(seeker.docked),
            closest_gap=seeker.closest,
            latch_axis_deg=None if seeker.latch is None else seeker.latch.axis_deg,
            latch_twist_deg=None if seeker.latch is None else seeker.latch.rotation_deg,
            events=dict(zip(PHASES, events, strict=True)),
            phases=durations(events),
            time_to_roll=watch.rolled,
            leader=watch.leader,
            sizes=phases.sizes,
            recovery_started=watch.recovery_started,
            terminated=watch.terminated,
            bound=bound,
            seconds=stats.seconds,
            final_tilt=tilt,
            final_modes=tuple(str(m) for m in watch.modes),
            idle_relapses=watch.relapses,
            mismatches=watch.mismatches,
            docks=len(seeker.docked),
            real_time_factor=stats.real_time_factor,
            program_share=stats.program_wall / stats.wall if stats.wall > 0 else 0.0,
            ticks=engine.describe(),
            schedule=setup.describe(),
        )
        engine.write(
            stats,
            {
                "snake": result.to_json(),
                "program": setup.config.as_dict(),
                "config": config.to_mapping(),
            },
        )
    return result


def snake_bound(setup: ProgramSetup, curl_seconds: float) -> float:
    """The stated bound: the curl's ramp and `CURL_SLACK`, then `recover.time_bound`."""
    return curl_seconds + CURL_SLACK + time_bound(setup)


def _capture_text(capture: DockTolerance) -> str:
    return (
        f"faces within {capture.distance * 1e3:g} mm, normals within {capture.axis_deg:g}°, "
        f"twist within {capture.rotation_deg:g}°"
    )


def _broadcast_curl(engine: Engine, host: CurlHost, cmd: Curl) -> None:
    now = engine.world.time
    for i in range(engine.config.modules):
        if host.command(i, cmd, now):
            engine.bridge.notes.append((now, i, Note("curl", cmd.modules)))


def _seek(engine: Engine, seeker: EndSeeker, phases: Phases) -> None:
    for a, b in seeker.seek(engine.loop, engine.world.time):
        phases.dock(engine.world.time, a, b)


def _stop_after_rolling(engine: Engine, watch: Watch) -> None:
    if watch.rolled is not None and engine.world.time >= watch.rolled + AFTER_ROLLED:
        engine.stop()


def demo_outputs(out: Path, *, fps: float = 4.0) -> list[Path]:
    """The demo step: a 6-module snake curls, closes, stands up and rolls away (MP4 if
    imageio-ffmpeg is there, else GIF) and its JSON summary.

    To keep ``make demo`` short it stands the loop with Table 3 as printed, with its mirror
    for the other side (9 steps, 13.2 s; it stands a flat loop 24 of 24 times, see
    ``docs/findings.md``) rather than the repaired table's 45 steps (37.5 s), the default of
    ``rolltrack sim snake``, and films 320 x 240 at 4 frames per simulated second."""
    from sim.record import can_write_mp4

    video = out / ("snake_6.mp4" if can_write_mp4() else "snake_6.gif")
    summary = out / "snake_6.json"
    result = run(SnakeConfig(table="printed"), Outputs(record=video, summary=summary, fps=fps))
    if not result.success:
        raise RuntimeError(f"the demo's snake failed: {result.failure()}")
    return [video, summary]
