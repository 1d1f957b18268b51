"""Faults during a recovery: a connector that breaks, a module that restarts, lost messages.

``run(config, outputs)`` is what ``rolltrack sim faults`` and the tests call: the recovery of
`sim.scenarios.recover` (a loop flat on its LEFT side, the module program on every module)
with the fault of a `sim.scenarios.configs.FaultsConfig` (the recovery's configuration, the
fault, its loss and break force), and what the program then did, set beside what the checker
says it does (`FaultResult.claim`, from ``rolltrack check recovery --faults ...`` and
`protocol.bounds`).

- ``break``: every connector breaks above `BREAK_FORCE` newtons (a load the fold-up reaches,
  rolling does not: 824 N against 402 N measured with the default 500 N constraints). The
  checker: once the loop opens, loop detection stabilises within
  `protocol.bounds.stabilisation_bound` ticks and every module off a loop is IDLE (the
  controller's *modes match the final topology*); the recovery is abandoned. Measured: the
  seconds from the first break until every module is IDLE, against that bound.
- ``restart``: the module two hops after the leader (or ``victim``) reboots when the leader
  starts step `RESTART_STEP`, or at the first control step at or after ``at`` seconds (a
  reboot relative to the leader waits until there is one: an elected leader's note, or the
  oracle's from power-up; `FaultResult.fired` says when it came). A reboot is a brown-out:
  the bridge feeds the module ``Start`` (its program's state is reset; messages in flight
  stay, and an oracle's leader is not told again) and its host forgets gait and ramp and
  holds the joints where they are until the program drives them again. The checker
  (recovery with a reboot, leader and size given): the leader still terminates, but
  recovery may end before the rebooted module performed the last step and the steps skew by
  more than one.
- ``restart-leader``: the leader reboots instead. The checker: the leader may never
  terminate (a fair lasso).
- ``loss-recovery``: the recovery layer's messages are lost with probability ``loss``
  (`LOSS`): the checker's model of a lossy network (``check recovery --faults loss``: leader
  and size given, so only recovery's messages travel). The checker: every property holds;
  the leader resends its current message every ``retransmit`` ticks (the circuit + 1) until
  it returns.
- ``loss``: every message of the program is lost with probability ``loss``, the probes of
  loop detection too. Nothing was checked for the whole program on a lossy network; the
  claim set beside it is the recovery layer's.

**Success** (issue 26), what ``rolltrack sim faults`` exits 0 on (`FaultResult.passed`):
for ``break``, what the checker says (every module IDLE within the bound); for the others,
that the loop stood after the fault (every module in a moving mode, the axle within 20° of
horizontal; for a reboot, at a control step after it), rolled a module length from there and
ends within 45° of upright, within the run. A run lasts ``seconds``, or by default
`RUN_FACTOR` times the stated bound of the fault-free recovery
(`sim.scenarios.recover.time_bound`): a reboot may come as late as that bound
(`reboot_refusal`), and a recovery started over then has a whole bound again; a lossy run
gets the same allowance for its retransmissions (a choice, not derived: the times to stand
are reported beside). ``break`` runs the stated bound as before. Beside it the result reports
the times to stand (from power-up, and from the fault), the messages the program sent until
the loop stood (each ``Send`` effect through the bridge, by layer), relapses to IDLE, and who
led before the fault and who leads at the end.
"""

from __future__ import annotations

import json
import math
from collections import Counter
from dataclasses import asdict, dataclass, field
from typing import Any

from protocol.bounds import stabilisation_bound
from protocol.controller import layer_state
from protocol.modes import Mode
from protocol.recovery import StepMsg
from sim.scenarios.config import ScenarioError
from sim.scenarios.configs import BREAK_FORCE, FAULTS, LOSS, REBOOTS, FaultsConfig, Outputs
from sim.scenarios.engine import Engine
from sim.scenarios.hosted import STAND_TILT_DEG, Watch, summary_numbers
from sim.scenarios.program import ProgramSetup, program_setup
from sim.scenarios.recover import AFTER_ROLLED, RecoverResult, time_bound
from sim.scenarios.recover import run as recover

__all__ = [
    "BREAK_FORCE",
    "FAULTS",
    "LOSS",
    "RESTART_STEP",
    "RUN_FACTOR",
    "FaultResult",
    "FaultsConfig",
    "Outputs",
    "fault_setup",
    "reboot_refusal",
    "run",
    "run_seconds",
]

RESTART_STEP = 10
"""The leader's step at which the restart comes (the fold-up: the loop half lifted)."""
AFTER_FAULT = 4.0
"""Seconds a run goes on after a break or a restart that ended the recovery."""
RUN_FACTOR = 2.0
"""A fault run (but ``break``) lasts this many stated bounds unless ``seconds`` says."""
UPRIGHT_END_DEG = 45.0
"""The loop's axle within this of horizontal at the end: it ends standing (as `recover`)."""

CLAIMS = {
    "break": "the loop opens: every module IDLE within the stabilisation bound; recovery abandoned",
    "restart": "the leader still terminates; recovery may end before the rebooted module "
    "performed the last step; steps may skew by more than one",
    "restart-leader": "the leader may never terminate (a fair lasso)",
    "loss-recovery": "every recovery property holds; the leader retransmits every circuit + 1 "
    "ticks",
    "loss": "(the recovery layer's claim) every recovery property holds; the leader retransmits",
}


@dataclass
class _FaultWatch:
    fault: str
    setup_modules: int
    at: float | None = None
    victim: int | None = None
    oracle: int | None = None
    fired: float | None = None
    target: int | None = None
    all_idle: float | None = None
    engine: Engine | None = None
    watch: Watch | None = None
    rebooted: list[tuple[float, str, str]] = field(default_factory=list)
    led_before: int | None = None
    relapses_before: int = 0
    stood_after: float | None = None
    rolled_after: float | None = None
    _centre: tuple[float, float] | None = None
    _seen: int = 0

    def __call__(self, engine: Engine, watch: Watch) -> None:
        self.engine, self.watch = engine, watch
        now = engine.world.time
        if self.fault == "break":
            if self.fired is None and engine.breaks:
                self.fired = engine.breaks[0][0]
                self.relapses_before = watch.relapses
            idle = all(m is Mode.IDLE for m in watch.modes)
            if self.fired is not None and self.all_idle is None and idle:
                self.all_idle = now
            if self.fired is not None and now > self.fired + AFTER_FAULT:
                engine.stop()
            return
        if self.target is not None:
            notes = engine.bridge.notes
            for when, module, note in notes[self._seen :]:
                if module == self.target and note.kind in ("size", "mode", "size-mismatch"):
                    self.rebooted.append((when, note.kind, str(note.data)))
            self._seen = len(notes)
        if self.fault in REBOOTS:
            if self.fired is None:
                self._maybe_reboot(engine, watch)
            elif now > self.fired:
                self._after(engine, watch)

    def _maybe_reboot(self, engine: Engine, watch: Watch) -> None:
        now, stack = engine.world.time, watch.setup.stack
        leader = current_leader(engine, watch, self.oracle)
        if self.at is not None:
            if now < self.at - 1e-9:
                return
            if self.victim is None and leader is None:
                return  # relative to the leader: wait for one
        else:
            if leader is None:
                return
            recovery = layer_state(stack, engine.bridge.states[leader], "recovery")
            if getattr(recovery, "step", -1) < RESTART_STEP:
                return
        n = self.setup_modules
        if self.victim is not None:
            self.target = self.victim
        else:
            assert leader is not None
            self.target = leader if self.fault == "restart-leader" else (leader + 2) % n
        self.fired, self.led_before = now, leader
        self.relapses_before = watch.relapses
        self._seen = len(engine.bridge.notes)
        engine.restart(self.target)

    def _after(self, engine: Engine, watch: Watch) -> None:
        """After the reboot: when the loop stands again, when it has rolled from there."""
        now = engine.world.time
        tilt, centre = engine.recorder.tilts[-1], engine.recorder.centres[-1]
        moving = all(m is not None and m.moving for m in watch.modes)
        if self.stood_after is None and moving and tilt <= STAND_TILT_DEG:
            self.stood_after, self._centre = now, (centre[0], centre[1])
        if self.rolled_after is None and self._centre is not None:
            moved = math.hypot(centre[0] - self._centre[0], centre[1] - self._centre[1])
            if moved >= watch.module_length:
                self.rolled_after = now
        if self.rolled_after is not None and now >= self.rolled_after + AFTER_ROLLED:
            engine.stop()


def current_leader(engine: Engine, watch: Watch, oracle: int | None = None) -> int | None:
    """The module that leads now: the last to note ``leader`` (elected), else the oracle's,
    else the first whose recovery layer says it leads (None: no leader yet)."""
    if watch.leader is not None:
        return watch.leader
    if oracle is not None:
        return oracle
    leaders = leaders_now(engine, watch)
    return leaders[0] if leaders else None


def leaders_now(engine: Engine, watch: Watch) -> tuple[int, ...]:
    """The modules whose recovery layer says they lead."""
    stack = watch.setup.stack
    return tuple(
        i
        for i, state in enumerate(engine.bridge.states)
        if getattr(layer_state(stack, state, "recovery"), "leader", False) is True
    )


@dataclass(frozen=True, slots=True)
class FaultResult:
    """One fault, what the program did, and what the checker says."""

    fault: str
    claim: str
    fired: float | None
    """When the fault came (the first break; the reboot), simulated seconds."""
    module: int | None
    """The module rebooted."""
    as_claimed: bool
    """Whether what happened is what the checker says (see `observed`)."""
    observed: str
    idle_after: float | None
    """Break: seconds from the break until every module was IDLE."""
    bound: float | None
    """Break: the stabilisation bound, seconds."""
    retransmissions: int
    """Loss: step messages the leader sent again."""
    rebooted: tuple[tuple[float, str, str], ...]
    """Restart: what the rebooted module noted afterwards (time, ``size``/``mode``, value)."""
    success: bool
    """The loop stood after the fault, rolled a module length and ends standing, within the
    run (module docstring); for a reboot that never came, False."""
    stood: bool
    """The loop stood after the fault (a reboot: at a control step after it)."""
    stood_at: float | None
    """When it stood (after the fault), simulated seconds from power-up."""
    stand_after_fault: float | None
    """Seconds from the fault to that stand (a lossy fault lasts from power-up: `stood_at`)."""
    rolled_at: float | None
    """When it had rolled a module length from where it stood after the fault."""
    run_seconds: float
    """The run's bound and length, simulated seconds."""
    messages_sent: int
    """The program's ``Send`` effects from power-up until the loop stood after the fault
    (until the end of the run if it never did)."""
    messages_by_layer: dict[str, int]
    """`messages_sent` by the layer of the program that sent them."""
    messages_total: int
    """Every ``Send`` of the run."""
    relapses: int
    """Times a module fell back to IDLE from another mode, in the whole run."""
    relapses_after: int
    """Of those, after the fault (a reboot's own fall to IDLE counts, if its module was in
    another mode)."""
    led_before: int | None
    """The leader when the fault came (a lossy fault: the first leader)."""
    leaders_after: tuple[int, ...]
    """The modules whose recovery layer says they lead at the end."""
    recover: RecoverResult

    @property
    def passed(self) -> bool:
        """What ``rolltrack sim faults`` exits 0 on: ``break`` as the checker says, every
        other fault a loop that stood and rolled."""
        return self.as_claimed if self.fault == "break" else self.success

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        data = summary_numbers({k: v for k, v in asdict(self).items() if k != "recover"})
        data["passed"] = self.passed
        data["recover"] = self.recover.to_json()
        return data

    def render(self) -> str:
        """For people: the fault, the claim, what happened, then the recovery's table."""

        def at(t: float | None) -> str:
            return "never" if t is None else f"{t:.2f} s"

        layers = ", ".join(f"{k} {v}" for k, v in sorted(self.messages_by_layer.items()))
        after = "" if self.stand_after_fault is None else f", {self.stand_after_fault:.2f} s after"
        led = "none" if self.led_before is None else f"module {self.led_before}"
        now = ", ".join(map(str, self.leaders_after)) or "none"
        head = [
            f"fault      {self.fault}" + ("" if self.fired is None else f" at {self.fired:.2f} s"),
            f"checker    {self.claim}",
            f"observed   {self.observed}",
            f"verdict    {'as the checker says' if self.as_claimed else 'NOT as claimed'}",
            f"stood      {at(self.stood_at)}{after}; rolled {at(self.rolled_at)}; run "
            f"{self.run_seconds:.1f} s: {'stood and rolled' if self.success else 'FAILED'}",
            f"messages   {self.messages_sent} sent until it stood ({layers}); "
            f"{self.messages_total} in the run",
            f"relapses   {self.relapses} to IDLE, {self.relapses_after} after the fault",
            f"leaders    before the fault {led}; at the end {now}",
        ]
        return "\n".join(head) + "\n\n" + self.recover.render()


def run_seconds(config: FaultsConfig, setup: ProgramSetup) -> float:
    """The run's length: ``seconds``, else `RUN_FACTOR` stated bounds (``break``: one)."""
    if config.seconds is not None:
        return config.seconds
    stated = time_bound(setup)
    return stated if config.fault == "break" else RUN_FACTOR * stated


def reboot_refusal(config: FaultsConfig, setup: ProgramSetup | None = None) -> str | None:
    """Why ``config``'s ``at`` lies outside what a run can test, or None: without
    ``seconds``, a reboot must come within the stated bound of the fault-free run (so that a
    recovery started over has a whole bound); with it, before its end (`FaultsConfig`)."""
    if config.at is None or config.seconds is not None:
        return None
    setup = setup or fault_setup(config)
    stated = time_bound(setup)
    if config.at < stated:
        return None
    return (
        f"`at` {config.at:g} s is outside the run: a reboot comes within the stated bound of "
        f"the recovery, {stated:.1f} s for {config.modules} modules (give `seconds` for a "
        "longer run)"
    )


def fault_setup(config: FaultsConfig) -> ProgramSetup:
    """The program, plans and timing of ``config`` (`sim.scenarios.program.program_setup`);
    `ScenarioError` for a program field the program refuses."""
    return program_setup(
        config.modules,
        config.table,
        params=config.params,
        leader=config.leader,
        torque=config.torque,
        share=config.share,
        one_table=config.one_table,
        **config.changes,
    )


def run(config: FaultsConfig, outputs: Outputs | None = None, *, gui: bool = False) -> FaultResult:
    """The recovery of ``config`` with its fault (module docstring), writing ``outputs``.
    A reboot moment outside the run raises `ScenarioError` before the physics starts."""
    fault = config.fault
    assert fault is not None  # a FaultsConfig names its fault
    setup = fault_setup(config)
    refused = reboot_refusal(config, setup)
    if refused is not None:
        raise ScenarioError(refused)
    spy = _FaultWatch(
        fault, config.modules, at=config.at, victim=config.victim, oracle=config.leader
    )
    result = recover(
        config,
        outputs,
        gui=gui,
        loss=config.loss if fault.startswith("loss") else 0.0,
        loss_layers=("recovery",) if fault == "loss-recovery" else (),
        break_force=config.break_force if fault == "break" else None,
        watchers=[spy],
        bound=run_seconds(config, setup),
        stop_when_rolled=fault not in REBOOTS,
    )
    resent = 0
    if spy.engine is not None and result.leader is not None:
        resent = count_leader_resends(spy.engine, result.leader)
    return _judge(config, spy, result, resent)


def _judge(
    config: FaultsConfig, spy: _FaultWatch, result: RecoverResult, resent: int
) -> FaultResult:
    fault = spy.fault
    idle_after = bound = None
    if fault == "break":
        setup = program_setup(result.modules, result.table, **config.changes)
        c = setup.config
        assert c.hormone_period is not None and c.timeout is not None
        ticks = stabilisation_bound(result.modules, c.delay, c.hormone_period, c.timeout)
        bound = setup.mapping.seconds(ticks)
        if spy.fired is None:
            observed, ok = "no connector broke", False
        else:
            idle_after = None if spy.all_idle is None else spy.all_idle - spy.fired
            ok = idle_after is not None and idle_after <= bound + 1e-9 and not result.success
            shown = "never" if idle_after is None else f"{idle_after:.3f} s"
            observed = (
                f"{result.connectors_broken} connector(s) broke; every module IDLE {shown} "
                f"after the first (bound {ticks} ticks = {bound:.3f} s); final modes "
                f"{', '.join(sorted(set(result.final_modes)))}"
            )
    elif fault.startswith("loss"):
        ok = result.success
        first = result.recovery_started
        observed = (
            f"{result.messages_lost} messages lost, {resent} step messages resent, "
            f"{result.idle_relapses} falls back to IDLE, first step "
            f"{'never' if first is None else f'at {first:.1f} s'}; "
            f"{'recovered' if result.success else 'did not recover'}"
            + ("" if result.time_to_stand is None else f", stood at {result.time_to_stand:.1f} s")
        )
    else:
        stood = "stood and rolled" if spy.rolled_after is not None else "did not stand and roll"
        when = "never" if spy.fired is None else f"at {spy.fired:.2f} s"
        terminated = "terminated" if result.terminated is not None else "never terminated"
        learnt = "; ".join(f"{kind} {value}" for _, kind, value in spy.rebooted) or "nothing"
        observed = (
            f"module {spy.target} rebooted {when}, then noted: {learnt}; the leader "
            f"{terminated}; the loop {stood} after it"
        )
        if fault == "restart":
            ok = result.terminated is not None
        else:
            ok = result.terminated is None or result.terminated < (spy.fired or 0.0)
    return FaultResult(
        fault=fault,
        claim=CLAIMS[fault],
        fired=spy.fired,
        module=spy.target,
        as_claimed=ok,
        observed=observed,
        idle_after=idle_after,
        bound=bound,
        retransmissions=resent,
        rebooted=tuple(spy.rebooted),
        recover=result,
        **_outcome(spy, result),
    )


def _outcome(spy: _FaultWatch, result: RecoverResult) -> dict[str, Any]:
    """Success, the times to stand, messages, relapses and leaders (`FaultResult`)."""
    if spy.fault in REBOOTS:
        stood_at, rolled_at = spy.stood_after, spy.rolled_after
        after = None if stood_at is None or spy.fired is None else stood_at - spy.fired
        led_before = spy.led_before
    else:  # a lossy fault lasts from power-up; a break: the recovery's own figures
        stood_at, rolled_at = result.time_to_stand, result.time_to_roll
        after = stood_at if spy.fault.startswith("loss") else None
        led_before = result.leader
    if spy.fired is not None:
        relapses_after = result.idle_relapses - spy.relapses_before
    else:
        relapses_after = result.idle_relapses if spy.fault.startswith("loss") else 0
    ends_up = result.final_tilt <= UPRIGHT_END_DEG
    success = stood_at is not None and rolled_at is not None and ends_up
    sent: Counter[str] = Counter()
    total = 0
    leaders: tuple[int, ...] = ()
    if spy.engine is not None and spy.watch is not None:
        until = math.inf if stood_at is None else stood_at + 1e-9
        for event in spy.engine.bridge.messages:
            if event.fate == "sent":
                total += 1
                if event.time <= until:
                    sent[str(getattr(event.msg, "layer", "?"))] += 1
        leaders = leaders_now(spy.engine, spy.watch)
    return {
        "success": success,
        "stood": stood_at is not None,
        "stood_at": stood_at,
        "stand_after_fault": after,
        "rolled_at": rolled_at,
        "run_seconds": result.bound,
        "messages_sent": sum(sent.values()),
        "messages_by_layer": dict(sorted(sent.items())),
        "messages_total": total,
        "relapses": result.idle_relapses,
        "relapses_after": relapses_after,
        "led_before": led_before,
        "leaders_after": leaders,
    }


def count_leader_resends(engine: Engine, leader: int) -> int:
    """Step messages the leader sent more than once (retransmissions)."""
    seen: dict[tuple[int, object], int] = {}
    for event in engine.bridge.messages:
        msg = getattr(event.msg, "msg", None)
        mine = event.fate == "sent" and event.sender.module == leader
        if mine and isinstance(msg, StepMsg) and msg.hop == 0:
            key = (msg.step, msg.side)
            seen[key] = seen.get(key, 0) + 1
    return sum(c - 1 for c in seen.values() if c > 1)


def write_json(result: FaultResult, path: str) -> None:
    """The result as JSON."""
    with open(path, "w", encoding="utf-8") as handle:
        json.dump(result.to_json(), handle, indent=2)
