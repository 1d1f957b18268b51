"""Scenario: turning while rolling (section 5) -- the module program switches to the twist.

``run(config, outputs)`` is what ``rolltrack sim turn`` and the tests call (a
`sim.scenarios.configs.TurnConfig`, and the `sim.scenarios.configs.Outputs` to write). The
loop stands on a module; every module runs the verified program (`protocol.controller.program`)
from power-up, hosted as in `sim.scenarios.recover`: it detects the loop, sizes it, elects and
rolls. `LEAD` seconds after every module is in ROLL, a TURN command is broadcast (the remote
of section 7.1); the mode layer switches each module to TURN (at a landing: the
``switch_at_landing`` fix), and the host runs the turning gait (`sim.turning`) in TURN. The
run measures, from `SETTLE` seconds after the command to the end (or to a fall):

- the heading rate (deg/s and deg/m) and the turning radius (`sim.scenarios.turn_measure`);
- a fall: the axle tilted beyond `FALL_TILT_DEG` or any module in RECOVERY (the run stops);
- the connector loads (N, force plus torque over half a face: `sim.connectors.Connector`)
  while rolling and while turning, and how much of the twist the roll joints reached;
- the track of the loop's centre, for the top view (`sim.turn_figures`).

Options: the counter-balancing pair, weakened motors in TURN (`sim.turning.WEAK_TORQUE`),
the connectors (``rigid``: pybullet's fixed constraint; ``soft``, ``softer``: the springs of
`sim.compliance`), and the program's ``switch_at_landing`` (off: the paper's program).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from protocol.automaton import Stack
from protocol.controller import layer_state
from protocol.modes import Mode, Remote
from sim.compliance import COMPLIANCES, ConnectorSprings
from sim.gaits import default_theta
from sim.layout import superbot_layout
from sim.scenarios.config import ScenarioConfig, ScenarioError
from sim.scenarios.configs import Outputs, TurnConfig
from sim.scenarios.engine import Engine
from sim.scenarios.hosted import hosted_engine, program_sensors, summary_numbers
from sim.scenarios.program import program_setup
from sim.scenarios.turn_measure import heading_fit, twist_reached
from sim.turning import WEAK_TORQUE, turning_mapping

__all__ = ["FALL_TILT_DEG", "FPS", "LEAD", "SETTLE", "Outputs", "TurnConfig", "TurnResult", "run"]

LEAD = 1.0
"""Seconds of rolling before the TURN command, at the least."""
PHASE_SPREAD = 0.5
"""The command comes a further ``u * PHASE_SPREAD`` seconds later, ``u`` uniform in [0, 1)
drawn from the seed: when a person presses TURN is not timed to the rolling cycle (about 0.4
s a module for six). Seeds are otherwise only the program's coin flips, which do not change
the rolling."""
BEFORE_FALL = 0.5
"""Seconds before a fall is detected that the heading fit leaves out (the tumble)."""
SETTLE = 1.0
"""Seconds after the command before the heading is measured (the switch and one landing)."""
FALL_TILT_DEG = 45.0
"""The loop has fallen once its axle tilts beyond this (as `sim.scenarios.roll` counts it)."""
SHORT_FIT = 4.0
"""Seconds of heading below which the rate is flagged as noisy in the text report."""
START_BOUND = 10.0
"""Seconds the program may take to roll from power-up."""
FPS = 10.0
"""Frames of the video per simulated second, unless `Outputs.fps` says."""


@dataclass
class _Watch:
    """Follows the run after every control step: modes, the command, a fall, the loads."""

    seconds: float
    command_at: float | None
    weak: float | None
    springs: ConnectorSprings | None
    lead: float = LEAD
    rolling: float | None = None
    commanded: float | None = None
    turning: float | None = None
    fell: float | None = None
    loads: dict[str, list[float]] = field(default_factory=lambda: {"roll": [], "turn": []})

    def __call__(self, engine: Engine) -> None:
        now = engine.world.time
        host = engine.host
        modes = list(getattr(host, "modes", []))
        if self.rolling is None:
            if modes and all(m is Mode.ROLL for m in modes):
                self.rolling = now
            elif now > START_BOUND:
                engine.stop()
            return
        due = self.rolling + self.lead if self.command_at is None else self.command_at
        if self.commanded is None and now >= due:
            engine.broadcast(Remote.TURN)
            self.commanded = now
        if self.turning is None and modes and all(m is Mode.TURN for m in modes):
            self.turning = now
        self._weaken(engine, modes)
        self._load(engine, "turn" if self.commanded is not None else "roll")
        tilt = engine.recorder.tilts[-1]
        if self.fell is None and (tilt > FALL_TILT_DEG or Mode.RECOVERY in modes):
            self.fell = now
            engine.stop()
        elif self.commanded is not None and now >= self.commanded + self.seconds:
            engine.stop()

    def _weaken(self, engine: Engine, modes: list[Mode | None]) -> None:
        if self.weak is None:
            return
        for module, mode in zip(engine.loop.modules, modes, strict=True):
            torque = self.weak if mode is Mode.TURN else engine.config.params.torque
            if module.params.torque != torque:
                module.params = replace(module.params, torque=torque)

    def _load(self, engine: Engine, phase: str) -> None:
        if self.springs is not None:
            self.loads[phase].append(max(self.springs.loads, default=0.0))
        else:
            self.loads[phase].append(
                max((c.load() for c in engine.loop.connectors() if c.docked), default=0.0)
            )


@dataclass(frozen=True, slots=True)
class TurnResult:
    """What one turning run measured (angles in degrees, lengths in m, loads in N)."""

    modules: int
    gamma: float
    counter_balance: bool
    weak_motors: bool
    connectors: str
    switch_at_landing: bool
    seed: int
    rolling_at: float | None
    commanded_at: float | None
    turning_at: float | None
    """When every module was in TURN."""
    fell_at: float | None
    deg_per_s: float
    deg_per_m: float
    radius: float
    speed: float
    measured_seconds: float
    distance: float
    twist_reached: float
    """Mean share of the commanded twist the twisted roll joints reached."""
    load_roll: float
    """Largest connector load while rolling before the command."""
    load_turn: float
    """Largest connector load after the command."""
    load_turn_mean: float
    closure_error_max: float
    real_time_factor: float
    late_switches: int = 0
    """Modules whose gait switched while they read TIPPING (the mode layer's ``late``
    monitor: the paper's late command during a fall)."""
    track: tuple[tuple[float, float], ...] = ()
    """The loop centre seen from above, 4 samples a second."""

    @property
    def fell(self) -> bool:
        """Whether the loop fell after the command."""
        return self.fell_at is not None

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict (the track only as its length)."""
        data = summary_numbers({k: v for k, v in asdict(self).items() if k != "track"})
        data["fell"] = self.fell
        data["radius"] = None if math.isinf(self.radius) else round(self.radius, 3)
        data["track_points"] = len(self.track)
        return data

    def render(self) -> str:
        """Lines for people."""
        twist = "with" if self.counter_balance else "without"
        weak = ", motors weakened in TURN" if self.weak_motors else ""
        head = (
            f"{self.modules} modules, gamma {self.gamma:g} deg {twist} the counter-balance"
            f"{weak}, {self.connectors} connectors, seed {self.seed}"
        )
        if self.commanded_at is None:
            return head + "\nthe loop never rolled: no TURN command was sent"
        radius = "straight" if math.isinf(self.radius) else f"{self.radius:.2f} m"
        if self.measured_seconds < SHORT_FIT:
            radius += (
                " (a short fit: the heading wobbles 10-20 deg a cycle; ask for more --seconds)"
            )
        fell = "no fall" if self.fell_at is None else f"FELL at {self.fell_at:.2f} s"
        return "\n".join(
            [
                head,
                f"rolling at {self.rolling_at:.2f} s, TURN at {self.commanded_at:.2f} s, every "
                f"module turning at {_t(self.turning_at)}; {fell}",
                f"heading rate {self.deg_per_s:+.2f} deg/s, {self.deg_per_m:+.2f} deg/m over "
                f"{self.measured_seconds:.1f} s and {self.distance:.2f} m "
                f"({self.speed:.2f} m/s); turning radius {radius}",
                f"twist reached {self.twist_reached:.0%} of gamma; connector load max "
                f"{self.load_roll:.0f} N rolling, {self.load_turn:.0f} N turning (mean "
                f"{self.load_turn_mean:.0f} N)",
                f"gait switched mid-fall on {self.late_switches} modules; real-time factor "
                f"{self.real_time_factor:.1f}x",
            ]
        )


def _t(value: float | None) -> str:
    return "never" if value is None else f"{value:.2f} s"


def run(config: TurnConfig, outputs: Outputs | None = None, *, gui: bool = False) -> TurnResult:
    """Roll, get TURN, turn for ``config.seconds`` (module docstring), writing ``outputs``;
    ``config.command_at`` sends TURN at that simulated time instead of `LEAD` seconds (and a
    seeded spread) after rolling."""
    outputs = outputs or Outputs()
    modules, seconds, command_at = config.modules, config.seconds, config.command_at
    changes: dict[str, Any] = config.changes | {"switch_at_landing": config.switch_at_landing}
    setup = program_setup(
        modules, config.table, params=config.params, torque=config.torque, **changes
    )
    scenario = ScenarioConfig(
        modules=modules,
        seconds=START_BOUND + LEAD + PHASE_SPREAD + seconds
        if command_at is None
        else command_at + seconds + 0.1,
        seed=config.seed,
        stance="module",
        sensors=program_sensors(config.fallen_hold),
        record=outputs.record_config(FPS),
        params=replace(config.params, torque=setup.torque),
        gui=gui,
    )
    layout = superbot_layout()
    try:
        turn = turning_mapping(
            modules,
            default_theta(modules),
            layout,
            gamma=config.gamma,
            counter_balance=config.counter_balance,
        )
    except ValueError as err:
        raise ScenarioError(str(err)) from None
    engine, _ = hosted_engine(scenario, setup, gait=config.gait, turn_gait=turn)
    with engine:
        stiffness = COMPLIANCES[config.connectors]
        springs = None if stiffness is None else ConnectorSprings(engine.loop, stiffness)
        if springs is not None:
            engine.before_step(lambda e: springs.apply())
        weak = setup.torque * WEAK_TORQUE if config.weak_motors else None
        lead = LEAD + float(np.random.default_rng(config.seed).uniform()) * PHASE_SPREAD
        watch = _Watch(seconds, command_at, weak, springs, lead)
        engine.watch(watch)
        stats = engine.run(write=False)
        result = _result(
            engine,
            watch,
            stats.real_time_factor,
            stats.closure_error_max,
            modules=modules,
            gamma=config.gamma,
            counter_balance=config.counter_balance,
            weak_motors=config.weak_motors,
            connectors=config.connectors,
            switch_at_landing=config.switch_at_landing,
            seed=config.seed,
        )
        engine.write(stats, {"turn": result.to_json(), "config": config.to_mapping()})
    return result


def _result(engine: Engine, watch: _Watch, rtf: float, closure: float, **given: Any) -> TurnResult:
    rec = engine.recorder
    t = np.asarray(rec.times)
    xy = np.asarray(rec.centres, dtype=float).reshape(-1, 3)[:, :2]
    start = None if watch.commanded is None else watch.commanded + SETTLE
    end = watch.fell - BEFORE_FALL if watch.fell is not None else math.inf
    window = (t >= start) & (t < end) if start is not None else np.zeros(len(t), bool)
    fit = heading_fit(t[window], np.asarray(rec.headings)[window], xy[window])
    rows = [r for r, w in zip(rec.rows, window, strict=True) if w]
    twist = twist_reached(rec.columns, rows, given["modules"], given["gamma"])
    stride = max(1, round(engine.config.rates.sample_hz / 4))
    turn_loads = watch.loads["turn"]
    stack = engine.bridge.automaton
    assert isinstance(stack, Stack)
    states = [layer_state(stack, st, "modes") for st in engine.bridge.states]
    late = len([st for st in states if getattr(st, "late", False)])
    return TurnResult(
        late_switches=late,
        rolling_at=watch.rolling,
        commanded_at=watch.commanded,
        turning_at=watch.turning,
        fell_at=watch.fell,
        deg_per_s=fit.deg_per_s,
        deg_per_m=fit.deg_per_m,
        radius=fit.radius,
        speed=fit.speed,
        measured_seconds=fit.seconds,
        distance=fit.distance,
        twist_reached=twist,
        load_roll=max(watch.loads["roll"], default=0.0),
        load_turn=max(turn_loads, default=0.0),
        load_turn_mean=float(np.mean(turn_loads)) if turn_loads else 0.0,
        closure_error_max=closure,
        real_time_factor=rtf,
        track=tuple((float(x), float(y)) for x, y in xy[::stride]),
        **given,
    )
