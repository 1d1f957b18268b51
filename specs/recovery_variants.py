"""Known-buggy variants of hop-counted recovery, each of which the checker must catch.

- `Bug.OWN_HOP`: a module takes the hop count it *received* as its own and passes on one
  more ("passes the modified message step, hopCount+1", read the other way), so the module
  after the leader runs the leader's row (*each module runs its own row*);
- `Bug.EARLY_TERMINATION`: the leader terminates when it sends the final step, not when
  the step returns (*terminates after every module performed the last step*);
- `Bug.ANY_RETURN`: the leader advances on any message that comes back, even an old or
  duplicated one (*steps in order* / *skew at most one step*, with a duplicate);
- `Bug.DROP_CURRENT`: with sequence numbers, a module drops a copy of the step it is on
  instead of passing it on, so a retransmission never gets round (*the leader terminates*,
  after a loss).

Variants of the fault-tolerant program's rules (``persist``, built on the resilient reading):

- `Bug.FORGETS_STEP`: a reboot keeps the sequence's side and row but not the last step
  performed (*ends only after every module performed the last step*, after a reboot);
- `Bug.NO_RESUME`: progress is kept, but a rebooted leader never resumes the sequence
  (*the leader terminates*, after the leader reboots: a fair lasso);
- `Bug.RESUME_NEXT`: a resuming leader starts the step after its current one instead of
  sending its current one again (*skew at most one step*, after the leader reboots).

`buggy_recovery` builds each on the fixed or paper reading it breaks; `BUG_FAULTS` is the
fault that exposes it.
"""

from __future__ import annotations

import enum

from protocol.automaton import Outcomes, stay
from protocol.plan import Plan
from protocol.recovery import Advance, Recovery, RecoveryState, StepMsg

__all__ = ["BUG_FAULTS", "PERSISTENT", "Bug", "buggy_recovery"]


class Bug(enum.Enum):
    OWN_HOP = "own-hop"
    EARLY_TERMINATION = "early-termination"
    ANY_RETURN = "any-return"
    DROP_CURRENT = "drop-current"
    FORGETS_STEP = "forgets-step"
    NO_RESUME = "no-resume"
    RESUME_NEXT = "resume-next"


BUG_FAULTS: dict[Bug, tuple[str, ...]] = {
    Bug.OWN_HOP: (),
    Bug.EARLY_TERMINATION: (),
    Bug.ANY_RETURN: ("dup",),
    Bug.DROP_CURRENT: ("loss",),
    Bug.FORGETS_STEP: ("restart",),
    Bug.NO_RESUME: ("restart-leader",),
    Bug.RESUME_NEXT: ("restart-leader",),
}
"""The fault each bug needs to show (none: it shows on a fault-free run)."""


class _OwnHop(Recovery):
    def own_hop(self, msg: StepMsg) -> int:
        return msg.hop  # the count it received: its row is the sender's

    def onward(self, msg: StepMsg, hop: int) -> StepMsg:
        return StepMsg(msg.step, min(hop + 1, self.hop_limit), msg.side)


class _EarlyTermination(Recovery):
    def _send_step(self, state: RecoveryState, step: int) -> Outcomes[RecoveryState]:
        out = super()._send_step(state, step)
        if step < self.last:
            return out
        (o,) = out
        done = self._terminate(o.state)[0]
        return stay(done.state, *o.effects, *done.effects)


class _AnyReturn(Recovery):
    def _returned(self, state: RecoveryState, msg: StepMsg, hop: int) -> Outcomes[RecoveryState]:
        if hop == state.size and not state.terminations:
            state = state._replace(awaiting=True)
            msg = StepMsg(state.step, msg.hop, msg.side)  # any return counts as the current
        return super()._returned(state, msg, hop)


class _DropCurrent(Recovery):
    def _step_message(self, state: RecoveryState, msg: StepMsg) -> Outcomes[RecoveryState]:
        if not (state.leader and state.step >= 0) and msg.step == state.step >= 0:
            return stay(state)
        return super()._step_message(state, msg)


class _ForgetsStep(Recovery):
    def reboot(self, state: RecoveryState) -> RecoveryState:
        return super().reboot(state)._replace(step=-1)


class _NoResume(Recovery):
    def resumes(self, state: RecoveryState) -> bool:
        return False


class _ResumeNext(Recovery):
    def _tick(self, state: RecoveryState) -> Outcomes[RecoveryState]:
        if self.resumes(state) and state.step < self.last and not state.terminated:
            return self._send_step(state, state.step + 1)
        return super()._tick(state)


_CLASSES: dict[Bug, type[Recovery]] = {
    Bug.OWN_HOP: _OwnHop,
    Bug.EARLY_TERMINATION: _EarlyTermination,
    Bug.ANY_RETURN: _AnyReturn,
    Bug.DROP_CURRENT: _DropCurrent,
    Bug.FORGETS_STEP: _ForgetsStep,
    Bug.NO_RESUME: _NoResume,
    Bug.RESUME_NEXT: _ResumeNext,
}

PERSISTENT = frozenset({Bug.FORGETS_STEP, Bug.NO_RESUME, Bug.RESUME_NEXT})
"""The bugs of the fault-tolerant program's rules (built with ``persist``)."""


def buggy_recovery(bug: Bug, modules: int, *, steps: int = 3, delay: int = 1) -> Recovery:
    """``bug`` on the reading it breaks: the paper's (return) for the first two; the fixed
    one (settle) for the next two, whose faults the fixes are meant to survive; the
    resilient one (settle, ``persist``) for the fault-tolerant program's."""
    plan = Plan.toy(modules=modules, steps=steps)
    if bug in (Bug.OWN_HOP, Bug.EARLY_TERMINATION):
        return _CLASSES[bug](plan, advance=Advance.RETURN)
    return _CLASSES[bug](
        plan,
        advance=Advance.SETTLE,
        settle=1,
        sequence=True,
        retransmit=modules * delay + 1,
        announce=True,
        check_size=True,
        hold=True,
        persist=bug in PERSISTENT,
    )
