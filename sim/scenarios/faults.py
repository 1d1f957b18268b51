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
- ``restart``: the module two hops after the leader reboots (``Start``: its program's state
  is reset, its host holds its joints) when the leader starts step `RESTART_STEP`. The
  checker (recovery with a reboot, leader and size given): the leader still terminates, but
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
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from typing import Any

from protocol.bounds import stabilisation_bound
from protocol.controller import layer_state
from protocol.modes import Mode
from protocol.recovery import StepMsg
from sim.scenarios.configs import BREAK_FORCE, FAULTS, LOSS, FaultsConfig, Outputs
from sim.scenarios.engine import Engine
from sim.scenarios.hosted import Watch, summary_numbers
from sim.scenarios.program import program_setup
from sim.scenarios.recover import RecoverResult
from sim.scenarios.recover import run as recover

__all__ = [
    "BREAK_FORCE",
    "FAULTS",
    "LOSS",
    "RESTART_STEP",
    "FaultResult",
    "FaultsConfig",
    "Outputs",
    "run",
]

RESTART_STEP = 10
"""The leader's step at which the restart comes (the fold-up: the loop half lifted)."""
AFTER_FAULT = 4.0
"""Seconds a run goes on after a break or a restart that ended the recovery."""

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
    fired: float | None = None
    target: int | None = None
    all_idle: float | None = None
    engine: Engine | None = None
    rebooted: list[tuple[float, str, str]] = field(default_factory=list)
    _seen: int = 0

    def __call__(self, engine: Engine, watch: Watch) -> None:
        self.engine = engine
        now, stack = engine.world.time, watch.setup.stack
        if self.fault == "break":
            if self.fired is None and engine.breaks:
                self.fired = engine.breaks[0][0]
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
        if self.fault in ("restart", "restart-leader") and self.fired is None:
            leader = watch.leader
            if leader is None:
                return
            recovery = layer_state(stack, engine.bridge.states[leader], "recovery")
            if getattr(recovery, "step", -1) >= RESTART_STEP:
                n = self.setup_modules
                self.target = leader if self.fault == "restart-leader" else (leader + 2) % n
                self.fired = now
                self._seen = len(engine.bridge.notes)
                engine.restart(self.target)


@dataclass(frozen=True, slots=True)
class FaultResult:
    """One fault, what the program did, and what the checker says."""

    fault: str
    claim: str
    fired: float | None
    """When the fault came (the first break; the restart), simulated seconds."""
    module: int | None
    """The module restarted."""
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
    recover: RecoverResult

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        data = summary_numbers({k: v for k, v in asdict(self).items() if k != "recover"})
        data["recover"] = self.recover.to_json()
        return data

    def render(self) -> str:
        """For people: the fault, the claim, what happened, then the recovery's table."""
        head = [
            f"fault      {self.fault}" + ("" if self.fired is None else f" at {self.fired:.2f} s"),
            f"checker    {self.claim}",
            f"observed   {self.observed}",
            f"verdict    {'as the checker says' if self.as_claimed else 'NOT as claimed'}",
        ]
        return "\n".join(head) + "\n\n" + self.recover.render()


def run(config: FaultsConfig, outputs: Outputs | None = None, *, gui: bool = False) -> FaultResult:
    """The recovery of ``config`` with its fault (module docstring), writing ``outputs``."""
    fault = config.fault
    assert fault is not None  # a FaultsConfig names its fault
    spy = _FaultWatch(fault, config.modules)
    result = recover(
        config,
        outputs,
        gui=gui,
        loss=config.loss if fault.startswith("loss") else 0.0,
        loss_layers=("recovery",) if fault == "loss-recovery" else (),
        break_force=config.break_force if fault == "break" else None,
        watchers=[spy],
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
        stood = "stood and rolled" if result.success else "did not stand"
        when = "" if spy.fired is None else f" at {spy.fired:.2f} s"
        terminated = "terminated" if result.terminated is not None else "never terminated"
        learnt = "; ".join(f"{kind} {value}" for _, kind, value in spy.rebooted) or "nothing"
        observed = (
            f"module {spy.target} rebooted{when}, then noted: {learnt}; the leader "
            f"{terminated}; the loop {stood}"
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
    )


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
