"""Hop-counted self-recovery (section 4 of the paper), as an automaton.

"Each module contains the same pre-programmed look-up table of joint angles (see Table 3) and
therefore every module has to know the total number of module in advance. Angles can be
looked up based on current reconfiguration *step* and *hopCount* from the leader in the
recovery sequence. Leader starts with sending out a message "step=0, hopCount=0". Each module
passes the modified message "step, hopCount+1" to the next module. [...] The control
terminates when the leader receives a message with hopCount equal to the number of module at
the final step." The hardware carried out "the recovery steps every 3 seconds" (section 7.1).

The reading implemented (each choice is a parameter; with every fix off it is the paper):

- Messages go out of BACK into the next module's FRONT (the loop order of section 5).
- A module receiving ``(step, h)`` has hop count ``h + 1``: the leader is hop 0 and sends
  ``(0, 0)``; module ``d`` hops after it receives ``d - 1``, so the leader receives ``N - 1``
  from the last module and counts ``N``: "hopCount equal to the number of modules". It looks
  up ``plan.angles(step, hop)`` (an `Actuate`) and passes ``(step, hop)`` on. Steps are
  numbered from 0; ``plan.last`` is ``LAST_STEP``.
- *When the leader starts the next step* is left open by the text (`Advance`): on a timer
  (``TIMER``, every ``period`` ticks, as the hardware's 3 s), when the step's message returns
  with hopCount N (``RETURN``), or ``settle`` ticks after it returns (``SETTLE``, time for the
  joints). The termination sentence singles out the final step: a separate rule for it is
  needed only if returns do not already drive the earlier steps, so it implies ``TIMER``
  (``docs/findings.md``). In every reading the leader terminates on the final step's return
  (``SETTLE`` waits ``settle`` ticks more).
- The leader starts, at its next tick (a pass of its control loop), once these inputs hold:
  it is the leader (``Update("election", Status.LEADER)``, any other value clears it), it
  knows N (``Update("ringsize", N)``), recovery is requested (``Update("modes",
  "recovery")``, the mode layer; any other mode value cancels a recovery under way), and its
  accelerometer says it lies on a side. Each input may come last. Non-leaders need no input
  to follow messages in the paper's reading. Every timer counts the leader's ticks from the
  tick that sent the step.
- The side the loop lies on (from ``Sense(Orientation)``) picks the table: a plan per side
  (`protocol.plan.Plan`; one plan serves both when only one is given, as the paper prints
  one). The leader's side travels in the message, so modules cannot disagree.
- A module ends recovery (``RecoveryStep >= LAST_STEP`` of Pseudocode 1) when it performs
  the final step; the leader when it terminates.
- An input withdrawn mid-sequence (N no longer known: the loop is gone; the leader no longer
  leads) cancels the sequence at that module (the paper does not say; this is our choice).

Fixes (each off in the paper's reading, see ``docs/findings.md``):

- ``sequence``: step numbers act as sequence numbers: a module performs a step only if it is
  newer than the last it performed, forwards a copy of its current step without acting
  again (so a retransmission can go round), and drops older ones.
- ``retransmit=R``: the leader sends its current message again every R ticks until it
  returns (the return is the acknowledgement). Needs ``RETURN`` or ``SETTLE``.
- ``announce``: after terminating, the leader sends `Done` round the loop, and a module ends
  recovery when `Done` reaches it, not at its own final step; the leader when `Done` returns.
- ``check_size``: a hop count that does not fit N (``h + 1 >= N`` at a non-leader, ``!= N``
  at the leader) means N is wrong: the module notes ``size-mismatch``, drops the message and
  stops, instead of looking up a row that may not exist. A module that does not know N (it
  rebooted, say) checks the hop count against the table's width alone.
- ``hold``: a module acts on a step message only while its mode requests recovery; it keeps
  the latest one until then (its own accelerometer may report the fall a moment after the
  leader's did) and forgets it when the mode is anything else.
- ``persist`` (the fault-tolerant program, not one of the paper's fixes): a module keeps the
  progress of the sequence under way -- the last step it performed, its row, the plan's
  side, whether it ended or (the leader) terminated -- in non-volatile memory
  (`Recovery.reboot`), so a reboot loses only its timers and inputs. The joints hold the
  pose of that step through the reboot (a labelled assumption: the servos keep their
  position while the module's processor restarts). An input withdrawn mid-sequence (the
  size or the leader, while a new epoch re-learns them) suspends the sequence instead of
  cancelling it; only the mode layer cancels it (the loop opened, or it stood). Once a
  sequence is under way its *anchor* (row 0: the rows are counted from it) drives it,
  whoever a later epoch elects; an anchor with nothing of its own in flight -- it rebooted,
  or its sequence was suspended -- *resumes* as soon as it knows N: it sends its current
  message again (the step, or `Done`). A sequence under way goes on whether the module's
  mode asks for recovery or not (a module rebooted as the loop stood wakes in ROLL), but not
  before the module knows N; a new leader waits ``start_wait`` ticks before it starts a
  sequence of its own. Monitor fields survive a reboot too.

A sequence cancelled or finished (the mode layer stops asking) leaves a module ready for the
next one: a loop that falls again is recovered again. The mode layer numbers its requests
(``Update("modes", ("recovery", k))``): a new number while a sequence has ended starts the
next one, for a loop that falls again before the mode layer has left RECOVERY.

The state also carries *monitor* fields (``faults``, ``terminations``) that no rule reads:
they record locally visible events the properties judge (a skipped step, a step performed
again with other angles, a row the table does not have).

Examples
--------
The leader of a ring of 2 starts at its first tick with every input there:

>>> from protocol.automaton import Update
>>> from protocol.election import Status
>>> from protocol.orientation import Orientation
>>> from protocol.plan import Plan
>>> r = Recovery(Plan.toy(modules=2, steps=2), advance=Advance.RETURN)
>>> s = r.initial()
>>> for event in (Sense(Orientation.FALLEN_LEFT), Update("election", Status.LEADER),
...               Update("ringsize", 2), Update("modes", "recovery")):
...     s = r.step(s, event)[0].state
>>> out = r.step(s, Tick())[0]
>>> out.effects
(Actuate(joints=(0.0, 90.0, 0.0)), Send(port=<Port.BACK: 1>, msg=StepMsg(step=0, hop=0, side=left)))
>>> r.describe(out.state)
'leader N=2 step 0 hop 0'
"""

from __future__ import annotations

import enum
from collections.abc import Hashable, Mapping
from dataclasses import dataclass
from typing import NamedTuple

from protocol.automaton import (
    Actuate,
    Automaton,
    AutomatonError,
    Effect,
    Event,
    Note,
    Outcomes,
    Receive,
    Send,
    Sense,
    Start,
    Tick,
    Update,
    stay,
)
from protocol.election import Status
from protocol.orientation import Orientation, Side
from protocol.plan import Plan
from protocol.topology import Port

__all__ = [
    "REQUEST",
    "Advance",
    "Done",
    "Fault",
    "Progress",
    "Recovery",
    "RecoveryState",
    "StepMsg",
]

REQUEST = "recovery"
"""The value of the mode layer that requests recovery (``Mode.RECOVERY`` is this string)."""


class Advance(enum.Enum):
    """When the leader starts the next step (the paper leaves it open)."""

    TIMER = "timer"  # (a) every `period` ticks, as the hardware's 3 s
    RETURN = "return"  # (b) when the step's message returns with hopCount = N
    SETTLE = "settle"  # (c) `settle` ticks after it returns


class Fault(enum.IntFlag):
    """Monitor flags: locally visible events that the properties judge (no rule reads them)."""

    NONE = 0
    SKIPPED = 1  # performed a step more than one after the last it performed
    REGRESSED = 2  # performed a step older than one it had performed
    OTHER_ANGLES = 4  # performed a step again with another hop count (other angles)
    NO_ROW = 8  # looked up a (step, hop) the table does not have
    MISMATCH = 16  # a hop count that does not fit N (check_size)
    UNSIZED = 32  # performed a step without knowing N


@dataclass(frozen=True, slots=True)
class StepMsg:
    """The recovery message: the step, the sender's hop count, the side of the plan."""

    step: int
    hop: int
    side: Side

    def __repr__(self) -> str:
        return f"StepMsg(step={self.step}, hop={self.hop}, side={self.side.value})"


@dataclass(frozen=True, slots=True)
class Done:
    """The end of recovery, sent round by the leader (``announce``)."""

    def __repr__(self) -> str:
        return "Done"


class Progress(NamedTuple):
    """What recovery publishes to the mode layer."""

    step: int  # the last step this module performed in this recovery (-1: none)
    ended: bool  # recovery is over, as far as this module knows
    failed: bool = False  # N was found wrong (check_size): recovery stopped


class RecoveryState(NamedTuple):
    """One module's recovery state, with the paper's names where it has them."""

    leader: bool = False
    size: int = 0  # N, 0 while unknown
    requested: bool = False
    side: Side | None = None  # the side its own accelerometer reports (None: not fallen)
    step: int = -1  # the last step performed in this recovery
    hop: int = -1  # its hop count from the leader
    plan_side: Side | None = None  # the side of the plan being run
    wait: int = -1  # leader: ticks before the next step or termination (-1: none pending)
    retry: int = -1  # leader: ticks before a retransmission (-1: none)
    awaiting: bool = False  # leader: its current message has not returned yet
    ended: bool = False
    failed: bool = False
    held: StepMsg | None = None  # hold: the latest step message kept until requested
    request: int = 0  # the number of the mode layer's request being served
    faults: Fault = Fault.NONE  # monitor
    terminated: bool = False  # leader: this sequence has terminated
    terminations: int = 0  # monitor (leader): terminations of this sequence, capped at 2


class Recovery(Automaton[RecoveryState]):
    """The hop-counted recovery sequence of section 4 (see the module docstring).

    Parameters
    ----------
    plans
        The table: one `Plan`, or one per `Side`. Every plan has the same number of steps.
    advance, period, settle
        When the leader starts the next step (`Advance`) and its timer lengths in ticks.
    sequence, retransmit, announce, check_size, hold
        The fixes (all off: the paper).
    persist
        Keep the sequence's progress across a reboot and resume it (see the module
        docstring); needs ``sequence``, ``retransmit`` and RETURN or SETTLE.
    start_wait
        With ``persist``: a leader ready to start a new sequence waits this many ticks
        first, so that a sequence under way, resumed by its anchor as soon as it knows N
        again, reaches it before it starts one of its own (a leader elected in a new epoch
        may be a module that rebooted before it performed the first step). A circuit and a
        tick suffices on a loop with a delivery deadline (``docs/findings.md``, *Faults*).
    hop_limit
        Hop counts saturate here (a module's counter is finite). Every rule compares a hop
        count with N or the table's width, both below the default ``modules + 2``, so
        saturation changes nothing but keeps a message that circles for ever (no leader to
        stop it) finite.
    """

    name = "recovery"
    sends_on = frozenset({Port.BACK})  # messages go round the ring one way

    def __init__(
        self,
        plans: Plan | Mapping[Side, Plan],
        *,
        advance: Advance = Advance.TIMER,
        period: int = 1,
        settle: int = 0,
        sequence: bool = False,
        retransmit: int | None = None,
        announce: bool = False,
        check_size: bool = False,
        hold: bool = False,
        persist: bool = False,
        start_wait: int = 0,
        hop_limit: int | None = None,
    ) -> None:
        self.plans: dict[Side, Plan] = (
            dict.fromkeys(Side, plans) if isinstance(plans, Plan) else dict(plans)
        )
        if not self.plans:
            raise AutomatonError("recovery needs at least one plan")
        for side in Side:
            self.plans.setdefault(side, next(iter(self.plans.values())))
        lasts = {p.last for p in self.plans.values()}
        if len(lasts) != 1:
            raise AutomatonError(f"the plans of the two sides differ in length: {sorted(lasts)}")
        self.last = lasts.pop()
        if period < 1:
            raise AutomatonError(f"the step period must be at least 1 tick, got {period}")
        if settle < 0:
            raise AutomatonError(f"the settle time must be at least 0 ticks, got {settle}")
        if retransmit is not None and (retransmit < 1 or advance is Advance.TIMER):
            raise AutomatonError(
                "retransmission needs RETURN or SETTLE (the return is the acknowledgement) "
                f"and a period of at least 1 tick, got {advance.value}, {retransmit}"
            )
        self.advance, self.period, self.settle = advance, period, settle
        self.sequence, self.retransmit, self.announce = sequence, retransmit, announce
        self.check_size, self.hold, self.persist = check_size, hold, persist
        if start_wait < 0 or (start_wait and not persist):
            raise AutomatonError(f"start_wait {start_wait} needs persist and must be >= 0")
        self.start_wait = start_wait
        if persist and (advance is Advance.TIMER or not sequence or retransmit is None):
            raise AutomatonError(
                "persist resumes a sequence by sending its current step again: it needs "
                "sequence numbers, retransmission and RETURN or SETTLE"
            )
        widest = max(p.modules for p in self.plans.values())
        self.hop_limit = widest + 2 if hop_limit is None else hop_limit
        if self.hop_limit <= widest:
            raise AutomatonError(f"hop_limit {self.hop_limit} must exceed the table's {widest}")

    # -- interface --------------------------------------------------------------------------
    def initial(self) -> RecoveryState:
        return RecoveryState()

    def publish(self, state: RecoveryState) -> Hashable:
        return Progress(state.step, state.ended, state.failed)

    def reboot(self, state: RecoveryState) -> RecoveryState:
        """With ``persist``: the sequence's progress and the monitors; else nothing."""
        if not self.persist:
            return self.initial()
        return RecoveryState(
            step=state.step,
            hop=state.hop,
            plan_side=state.plan_side,
            ended=state.ended,
            terminated=state.terminated,
            faults=state.faults,
            terminations=state.terminations,
        )

    def describe(self, state: RecoveryState) -> str:
        who = f"leader N={state.size}" if state.leader else f"N={state.size or '?'}"
        if state.failed:
            return f"{who} FAILED (size mismatch)"
        if state.ended:
            return f"{who} ended"
        if state.step < 0:
            return f"{who} {'requested' if state.requested else 'idle'}"
        return f"{who} step {state.step} hop {state.hop}"

    def step(self, state: RecoveryState, event: Event) -> Outcomes[RecoveryState]:
        if isinstance(event, Start):
            return stay(self.reboot(state))
        if isinstance(event, Update):
            return self._update(state, event)
        if isinstance(event, Sense):
            reading = event.reading
            if not isinstance(reading, Orientation):
                return stay(state)
            return stay(state._replace(side=reading.side))
        if isinstance(event, Tick):
            return self._tick(state)
        if isinstance(event, Receive) and event.port is Port.FRONT:
            if isinstance(event.msg, StepMsg):
                return self._step_message(state, event.msg)
            if isinstance(event.msg, Done):
                return self._done(state)
        return stay(state)

    # -- inputs -------------------------------------------------------------------------------
    def _update(self, state: RecoveryState, event: Update) -> Outcomes[RecoveryState]:
        if event.layer == "election":
            leader = event.value is Status.LEADER
            if self.persist:  # mid-sequence the anchor drives, whoever is elected
                return stay(state._replace(leader=leader))
            if state.leader and not leader and state.step >= 0:
                return stay(self._reset(state._replace(leader=False)))  # leadership withdrawn
            return stay(state._replace(leader=leader))
        if event.layer == "ringsize":
            size = event.value if isinstance(event.value, int) and event.value >= 2 else 0
            if size < 2 and state.size >= 2 and state.step >= 0:
                if self.persist:  # suspended while the size is learned again
                    return stay(self._suspend(state._replace(size=0)))
                return stay(self._reset(state._replace(size=0)))  # the loop is gone
            return self._release(state._replace(size=size))
        if event.layer == "modes":
            value = event.value
            number = value[1] if isinstance(value, tuple) and len(value) == 2 else 0
            wanted = value == REQUEST or (isinstance(value, tuple) and value[:1] == (REQUEST,))
            if wanted and state.requested and number != state.request:
                again = self._reset(state)._replace(requested=True, request=number)
                return self._release(again)
            if wanted and not state.requested:
                return self._release(state._replace(requested=True, request=number))
            if not wanted and state.requested:
                return stay(self._reset(state))
            if not wanted:
                return stay(state._replace(held=None))
        return stay(state)

    def _release(self, state: RecoveryState) -> Outcomes[RecoveryState]:
        """Act on a held message once what it waited for is there."""
        if state.held is None or not self._may_act(state):
            return stay(state)
        return self._step_message(state._replace(held=None), state.held)

    def _may_act(self, state: RecoveryState) -> bool:
        """Whether a step message can be acted on now (else ``hold`` keeps it). With kept
        progress a sequence under way goes on, asked or not: a module rebooted as it ended
        may wake on a loop that already stands, and the loop's end must still go round."""
        if self.persist and state.step >= 0:
            return state.size >= 2  # but not before the module knows N again
        return not (self.hold and not state.requested)

    @staticmethod
    def _suspend(state: RecoveryState) -> RecoveryState:
        """A sequence under way stops driving (no timer, nothing awaited) but keeps its
        progress; a leader resumes it (`Recovery.resumes`)."""
        return state._replace(wait=-1, retry=-1, awaiting=False)

    def drives(self, state: RecoveryState) -> bool:
        """Whether this module drives the sequence: the leader; with ``persist``, once a
        sequence is under way, its anchor (row 0), whoever a later epoch elects."""
        if self.persist and state.step >= 0:
            return state.hop == 0
        return state.leader

    def resumes(self, state: RecoveryState) -> bool:
        """``persist``: the anchor of a sequence under way (row 0), knowing N, with nothing
        of its own in flight: it sends its current message again (asked to recover or not:
        see `Recovery._may_act`)."""
        inputs = state.size >= 2
        under_way = state.step >= 0 and state.hop == 0 and not state.ended and not state.failed
        idle = not state.awaiting and state.wait < 0
        return self.persist and inputs and under_way and idle and state.plan_side is not None

    def _reset(self, state: RecoveryState) -> RecoveryState:
        """Recovery cancelled or finished: keep what the module knows, forget the sequence."""
        return RecoveryState(
            leader=state.leader,
            size=state.size,
            side=state.side,
            faults=state.faults,
        )

    @staticmethod
    def ready(state: RecoveryState) -> bool:
        """The leader may start: it leads, knows N, is asked to, knows its side, has not run."""
        inputs = state.leader and state.size >= 2 and state.requested and state.side is not None
        return inputs and state.step < 0 and not state.ended and not state.failed

    def _send_step(self, state: RecoveryState, step: int) -> Outcomes[RecoveryState]:
        """The leader performs ``step`` and sends it round."""
        side = state.plan_side
        assert side is not None
        angles = self.plans[side].angles(step, 0)
        wait = self.period if self.advance is Advance.TIMER and step < self.last else -1
        state = state._replace(
            step=step, wait=wait, awaiting=True, retry=self._retry_period(), hop=0
        )
        return stay(state, Actuate(angles), Send(Port.BACK, StepMsg(step, 0, side)))

    def _retry_period(self) -> int:
        return -1 if self.retransmit is None else self.retransmit

    # -- the leader's clock ---------------------------------------------------------------
    def _tick(self, state: RecoveryState) -> Outcomes[RecoveryState]:
        if self.ready(state):
            if self.start_wait and state.wait != 0:
                if state.wait < 0:
                    return stay(state._replace(wait=self.start_wait - 1))
                return stay(state._replace(wait=state.wait - 1))
            assert state.side is not None
            return self._send_step(state._replace(hop=0, plan_side=state.side), 0)
        if state.step < 0 and state.wait >= 0:
            return stay(state._replace(wait=-1))  # no longer ready: the countdown is off
        if self.resumes(state):
            resumed = state._replace(awaiting=True, retry=self._retry_period())
            return stay(resumed, Note("recovery-resumed", state.step), self._resend(state))
        if not self.drives(state) or state.step < 0 or state.failed:
            return stay(state)
        effects: list[Effect] = []
        if state.retry > 0 and state.awaiting and not state.ended:
            retry = state.retry - 1
            if retry == 0:
                effects.append(self._resend(state))
                retry = self._retry_period()
            state = state._replace(retry=retry)
        if state.wait > 0:
            state = state._replace(wait=state.wait - 1)
            if state.wait == 0:
                state = state._replace(wait=-1)
                if self.advance is Advance.TIMER or state.step < self.last:
                    outcome = self._send_step(state, state.step + 1)[0]
                    return stay(outcome.state, *effects, *outcome.effects)
                return self._terminate(state, tuple(effects))
        return stay(state, *effects)

    def _resend(self, state: RecoveryState) -> Send:
        return Send(Port.BACK, self._current_message(state))

    def _current_message(self, state: RecoveryState) -> Hashable:
        if self.announce and state.terminated:
            return Done()
        assert state.plan_side is not None
        return StepMsg(state.step, 0, state.plan_side)

    def _terminate(
        self, state: RecoveryState, effects: tuple[Effect, ...] = ()
    ) -> Outcomes[RecoveryState]:
        """The final step has gone round: the control terminates."""
        terminated = state._replace(
            terminated=True, terminations=min(2, state.terminations + 1), wait=-1
        )
        note = Note("recovery-terminated", state.step)
        if self.announce:
            retry = self._retry_period()
            out = terminated._replace(awaiting=True, retry=retry)
            return stay(out, *effects, note, Send(Port.BACK, Done()))
        return stay(terminated._replace(awaiting=False, ended=True), *effects, note)

    # -- messages ---------------------------------------------------------------------------
    def _step_message(self, state: RecoveryState, msg: StepMsg) -> Outcomes[RecoveryState]:
        if not self._may_act(state):
            return stay(state._replace(held=msg))
        if state.failed:
            return stay(state)
        hop = self.own_hop(msg)
        if self.drives(state) and state.step >= 0:
            return self._returned(state, msg, hop)
        if self.check_size and (
            hop >= self.plans[msg.side].modules or (state.size >= 2 and hop >= state.size)
        ):
            return self._mismatch(state)
        if self.sequence and state.step >= 0:
            if msg.step < state.step:
                return stay(state)  # old: dropped
            if msg.step == state.step:
                return stay(state, Send(Port.BACK, self.onward(msg, hop)))
        return self._perform(state, msg, hop)

    # -- hooks a known-buggy variant overrides (specs.recovery_variants) ---------------------
    def own_hop(self, msg: StepMsg) -> int:
        """The hop count of a module receiving ``msg``: one more than the sender's."""
        return min(msg.hop + 1, self.hop_limit)

    def onward(self, msg: StepMsg, hop: int) -> StepMsg:
        """The message a module with hop count ``hop`` passes on."""
        return StepMsg(msg.step, hop, msg.side)

    def _perform(self, state: RecoveryState, msg: StepMsg, hop: int) -> Outcomes[RecoveryState]:
        faults = state.faults
        if state.step >= 0 and msg.step > state.step + 1:
            faults |= Fault.SKIPPED
        if state.step >= 0 and msg.step < state.step:
            faults |= Fault.REGRESSED
        if state.hop >= 0 and hop != state.hop:
            faults |= Fault.OTHER_ANGLES
        if state.size < 2:
            faults |= Fault.UNSIZED
        plan = self.plans[msg.side]
        effects: list[Effect] = []
        if not (0 <= msg.step <= plan.last and 0 <= hop < plan.modules):
            faults |= Fault.NO_ROW
            effects.append(Note("no-row", (msg.step, hop)))
        else:
            effects.append(Actuate(plan.angles(msg.step, hop)))
        effects.append(Send(Port.BACK, self.onward(msg, hop)))
        ended = state.ended or (msg.step >= self.last and not self.announce)
        new = state._replace(step=msg.step, hop=hop, plan_side=msg.side, faults=faults, ended=ended)
        return stay(new, *effects)

    def _returned(self, state: RecoveryState, msg: StepMsg, hop: int) -> Outcomes[RecoveryState]:
        """A step message reaches the leader: the circuit of ``msg.step`` is complete?"""
        if hop != state.size:
            if self.check_size:
                return self._mismatch(state)
            return self._perform(state, msg, hop)  # the paper: a module passes it on
        if msg.step != state.step or not state.awaiting or state.terminated:
            return stay(state)  # an old or duplicate return
        state = state._replace(awaiting=False, retry=-1)
        if msg.step >= self.last:
            if self.advance is Advance.SETTLE and self.settle > 0:
                return stay(state._replace(wait=self.settle))
            return self._terminate(state)
        if self.advance is Advance.RETURN:
            return self._send_step(state, state.step + 1)
        if self.advance is Advance.SETTLE:
            if self.settle == 0:
                return self._send_step(state, state.step + 1)
            return stay(state._replace(wait=self.settle))
        return stay(state)  # TIMER: the timer drives the steps

    def _done(self, state: RecoveryState) -> Outcomes[RecoveryState]:
        if not self.announce or state.failed:
            return stay(state)
        if self.drives(state) and state.terminated:
            if state.ended:
                return stay(state)
            return stay(state._replace(ended=True, awaiting=False, retry=-1))
        if not self._may_act(state):
            return stay(state)
        return stay(state._replace(ended=True), Send(Port.BACK, Done()))

    def _mismatch(self, state: RecoveryState) -> Outcomes[RecoveryState]:
        new = state._replace(failed=True, faults=state.faults | Fault.MISMATCH, wait=-1, retry=-1)
        return stay(new, Note("size-mismatch", state.size))
