"""A `protocol.system.System`'s actions one at a time, and its next keys without actions.

Two views of `protocol.transitions.Transitions.successors`, each cheaper for one user:

- **One action at a time**, for partial-order reduction (`protocol.checker.por`) and one-
  scheduler models (`protocol.checker.reduce.Scheduled`): `Stepwise.actions` lists the enabled
  actions without computing their outcomes, `Stepwise.next` computes one action's. On a plain
  system they are `Stepwise.plain_actions` and `Stepwise.plain_next` on the decoded vector;
  a subclass that changes `successors` gets both from its `successors` (correct, not faster).
- **Next keys only**, for safety checks (`Stepwise.next_keys`): every next key action by
  action, with no `Action` or `Fraction` made.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from protocol.checker.model import Action, ActionKind, Branches, Key
from protocol.interning import StepOut
from protocol.network import Order, Startup
from protocol.slots import CRASHED_ID, EMPTY, NOT_STARTED_ID, RECEIVE, START, TICK
from protocol.transitions import ONE, Transitions, first_indices, merge_branches

__all__ = ["Stepwise"]


class Stepwise(Transitions):
    """`Transitions` plus its actions one at a time and its next keys (module docstring)."""

    if TYPE_CHECKING:

        def describe_state(self, key: Key) -> str: ...

    def has_plain_successors(self) -> bool:
        """Whether `successors` is `System`'s own composition (no subclass changes it), so
        that `plain_actions`, `plain_next` and `next_keys` describe this model."""
        return type(self).successors is Transitions.successors

    # -- actions and their effects, one at a time (for partial-order reduction) ----------------
    def actions(self, key: Key) -> list[Action]:
        """The actions enabled in ``key``, in the order `successors` lists them.

        ``[(a, self.next(key, a)) for a in self.actions(key)] == self.successors(key)``; a
        subclass that changes `successors` gets both from it (correct, not faster).
        """
        if not self.has_plain_successors():
            return [a for a, _ in self.successors(key)]
        return self.plain_actions(self.decode(key))

    def next(self, key: Key, action: Action) -> Branches:
        """The distribution over next keys of one enabled ``action`` in ``key``."""
        if not self.has_plain_successors():
            for a, branches in self.successors(key):
                if a == action:
                    return branches
            raise ValueError(f"{action} is not enabled in {self.describe_state(key)}")
        return self.plain_next(self.decode(key), action)

    def plain_actions(self, vec: list[int]) -> list[Action]:
        """The actions `System` itself enables in state vector ``vec``, in the order of its
        `successors` (a subclass's own actions are not among them)."""
        out: list[Action] = []
        net, n = self.network, self.n
        for ch in range(self.channels):
            cid = vec[n + ch]
            if cid == EMPTY:
                continue
            content = self.contents.values[cid]
            indices = [0] if net.order is Order.FIFO else first_indices(content)
            out += [Action(ActionKind.DELIVER, ch, idx) for idx in indices]
            if net.lossy:
                out += [Action(ActionKind.DROP, ch, idx) for idx in indices]
            if net.duplicating and net.capacity is not None and len(content) < net.capacity:
                out += [Action(ActionKind.DUP, ch, idx) for idx in indices]
        live = [m for m in range(n) if vec[m] > NOT_STARTED_ID]
        if self.ticks and not net.timed:
            out += [self._tick_action[m] for m in live]
        elif self.ticks and all(
            vec[n + ch] == EMPTY or self._age(vec[n + ch]) >= 0 for ch in range(self.channels)
        ):
            out.append(Action(ActionKind.TICK))
        if self.startup is Startup.INTERLEAVED:
            out += [Action(ActionKind.START, m) for m in range(n) if vec[m] == NOT_STARTED_ID]
        if not self.environment.quiet:
            out += self._environment_enabled(vec, live)
        return out

    def _environment_enabled(self, vec: list[int], live: list[int]) -> list[Action]:
        env, b = self.environment, self.layout.budget_slot
        changes, crashes, senses, commands = vec[b : b + 4]
        out: list[Action] = []
        if changes:
            mask = self.layout.mask(vec)
            used = {e for i, lk in enumerate(self.links) if mask >> i & 1 for e in lk.ends}
            out += [
                Action(ActionKind.ATTACH, i)
                for i in self.wiring.attachable
                if not mask >> i & 1 and not set(self.links[i].ends) & used
            ]
            out += [Action(ActionKind.DETACH, i) for i in self.wiring.detachable if mask >> i & 1]
        if crashes:
            out += [Action(ActionKind.CRASH, m) for m in env.crash if vec[m] != CRASHED_ID]
        if env.restarts:
            out += [Action(ActionKind.RESTART, m) for m in range(self.n) if vec[m] == CRASHED_ID]
        if senses:
            out += [Action(ActionKind.SENSE, m, r) for r in range(len(env.readings)) for m in live]
        for c in range(len(env.commands)) if commands else ():
            targets = [-1] if env.broadcast else live
            out += [Action(ActionKind.COMMAND, m, c) for m in targets]
        return out

    def plain_next(self, vec: list[int], action: Action) -> Branches:
        """The distribution over next keys of ``action``, one of `plain_actions` of ``vec``,
        as `System` itself takes it (`ValueError` if it is not enabled)."""
        kind, a, b = action
        if kind == ActionKind.DELIVER:
            return self._deliver(vec, a, b)
        if kind == ActionKind.TICK and a >= 0:
            sensed = None if self._sensor is None else vec[self._sensor]
            return merge_branches(self, self._apply(ONE, vec, a, TICK, sensed))
        if kind == ActionKind.START:
            return merge_branches(self, self._apply(ONE, vec, a, START, None, fresh=True))
        out: list[tuple[Action, Branches]] = []
        if kind in (ActionKind.DROP, ActionKind.DUP):
            self._channel_actions(vec, out)
        elif kind == ActionKind.TICK:
            self._tick_actions(vec, out)
        else:
            self._environment_actions(vec, out)
        for found, branches in out:
            if found == action:
                return branches
        raise ValueError(f"{action} is not enabled in {self.describe_state(self.encode(vec))}")

    # -- the safety fast path: next keys only ---------------------------------------------------
    def next_keys(self, key: Key) -> list[Key] | None:
        """Every next key, action by action (each action's own duplicates merged), in the
        order of `successors`: its keys without actions or probabilities, so no `Fraction`
        is made. For safety checks (`protocol.checker.bfs.explore` without edges). None when
        a subclass changes `successors`, or a random walk samples outcomes."""
        if not self.has_plain_successors() or self.sampler is not None:
            return None
        return [k for keys in self.keys_by_action(self.decode(key)) for k in keys]

    def keys_by_action(self, vec: list[int]) -> list[list[Key]]:
        """For each action `System` itself enables in ``vec`` (as `plain_actions` lists
        them), its next keys, each once (for `next_keys` and a subclass's version of it)."""
        out: list[list[Key]] = []
        n, net = self.n, self.network
        simple = net.order is Order.FIFO and not net.lossy and not net.duplicating
        if simple:
            for ch in range(self.channels):
                if vec[n + ch] != EMPTY:
                    out.append(self._deliver_keys(vec, ch))
        else:
            slow: list[tuple[Action, Branches]] = []
            self._channel_actions(vec, slow)
            out += [[k for _, k in b] for _, b in slow]
        if self.ticks and not net.timed:
            sensed = None if self._sensor is None else vec[self._sensor]
            memo = self._step_memo
            for m in range(n):
                if vec[m] > NOT_STARTED_ID:
                    step = (vec[m], TICK, sensed)
                    outs = memo.get(step) or self._step(*step)
                    out.append(self._outcome_keys(vec, m, outs))
        rest: list[tuple[Action, Branches]] = []
        if self.ticks and net.timed:
            self._tick_actions(vec, rest)
        if self.startup is Startup.INTERLEAVED:
            for m in range(n):
                if vec[m] == NOT_STARTED_ID:
                    rest.append(
                        (
                            Action(ActionKind.START, m),
                            self.plain_next(vec, Action(ActionKind.START, m)),
                        )
                    )
        if not self.environment.quiet:
            self._environment_actions(vec, rest)
        out += [[k for _, k in b] for _, b in rest]
        return out

    def _outcome_keys(self, vec: list[int], m: int, outs: tuple[StepOut, ...]) -> list[Key]:
        """The keys after module ``m`` takes each outcome (merged, first occurrence kept)."""
        if len(outs) == 1:
            return [self._pack_or_overflow(self._certain(vec, m, outs[0]))]
        return list(dict.fromkeys(self._pack_or_overflow(self._certain(vec, m, o)) for o in outs))

    def _deliver_keys(self, vec: list[int], ch: int) -> list[Key]:
        """`_deliver` of a FIFO channel's head, keys only."""
        slot = n_slot = self.n + ch
        popped = self._pop_memo.get((vec[slot], 0)) or self._pop(vec[slot], 0)
        entry, rest = popped
        m = self._dst[ch].module
        sid = vec[m]
        if sid <= NOT_STARTED_ID:
            return [k for _, k in self._deliver(vec, ch, 0)]
        mid = entry[0] if self.network.timed else entry
        arg = (int(self._dst[ch].port), mid)
        outs = self._step_memo.get((sid, RECEIVE, arg)) or self._step(sid, RECEIVE, arg)
        saved, vec[n_slot] = vec[n_slot], rest
        try:
            return self._outcome_keys(vec, m, outs)
        finally:
            vec[n_slot] = saved
