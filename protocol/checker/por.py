"""Partial-order reduction for safety: stubborn sets over declared footprints, a BFS proviso.

In a state where several modules can act, their actions often commute: delivering a message
to module 1 and ticking module 3 reach the same state in either order. Exploring one order
suffices for safety when the choice is made with the standard conditions, checked here:

- **C0, non-emptiness.** A state with an enabled action gets a non-empty ample set.
- **C1, dependency closure** (Valmari's strong stubborn sets; the vocabulary below is
  `protocol.checker.footprints`, re-exported here). Each transition of the model
  (`transition_of`: a delivery on a channel, a module's tick, a crash...) has a *footprint*
  (`Footprint`: the tokens it reads and writes: a module's state ``("m", i)``, the head
  ``("h", c)`` or the tail ``("t", c)`` of a channel, the link mask, an environment budget,
  a world slot) and a *guard* (the tokens whose writers may enable it). Two transitions are
  dependent when one writes what the other reads or writes. Starting from one enabled
  transition, the set ``T`` is closed under: an enabled member adds every transition
  dependent on it (enabled or not), a disabled member adds every writer of its guard (a
  necessary enabling set). Then no run that avoids ``T`` can disable or reorder a member of
  ``T``; the ample set is the enabled part of ``T``. A channel of bounded capacity makes its
  head and tail one token: whether a send overflows depends on whether the delivery came
  first. A module sends only on the ports its automaton declares (`Automaton.sends_on`,
  checked on every step), so a channel it never sends on can never be enabled by it.
- **C2, invisibility.** Each `always`/`sometimes` property declares what it reads
  (`protocol.checker.properties.Reads`: a projection of every module's local state, the
  channels, the topology, the environment's budgets and world). An ample set smaller than
  the enabled set must contain only invisible actions: no outcome changes anything the
  properties read, and none overfills a channel (``OVERFLOW`` counts as visible). The test
  is made on the outcomes in the current state; it holds wherever the action is taken later
  on a run avoiding ``T``, because such runs never write what the action reads. A property
  that declares nothing reads everything: every action is visible and nothing is reduced.
- **C3, the cycle proviso for breadth-first search** (in `protocol.checker.bfs`). Stored
  states are numbered in the order they are found, and BFS expands them in that order. An
  ample set is used only if every next state is new or numbered *after* the state being
  expanded; if one is the state itself or an earlier one (already expanded: a previous level
  or earlier in this one), the next candidate (another seed's stubborn set) is tried, and
  when none is left the state is expanded fully. On a cycle of the reduced graph the
  numbers cannot increase along every edge, so some edge goes to a state numbered no later:
  its source was expanded fully. Every cycle has a fully expanded state, which is the
  condition (C3') under which C0-C2 preserve every stutter-invariant property, reachability
  of a state satisfying a predicate among them [Clarke, Grumberg, Peled, Model Checking,
  ch. 10]. The usual depth-first proviso (no action back to the stack) is not sound for BFS,
  which has no stack; this one is the "earlier in the order of expansion" proviso.

What is preserved: every verdict of `always`, `sometimes` and `deadlock` (stubborn sets keep
every reachable state without successors; ``OVERFLOW`` is one), and the set of combinations of
property values met in reachable states. What is not: the length of the shortest trace. BFS
finds a shortest trace of the *reduced* graph, a real run of the model, possibly longer than
the shortest run of the full model (an invisible action of another module may be taken
first). The tests compare lengths on every model of the suite and assert the traces replay.

With symmetry reduction, ample sets are computed on the canonical representative of each
orbit and the proviso on the quotient's numbering: footprints are built from the topology,
so automorphisms map dependency and guards onto themselves, and properties are symmetric
(checked by the explorer); that is the setting of Emerson, Jha and Peled (1997), whose
combination preserves the same properties.

Liveness (`eventually`, `stabilises` under weak fairness) is refused (`ReductionError`): an
ample set may postpone a fairly enabled action of another module for ever within the
reduced graph, so fair cycles of the reduced graph are not those of the model, and no
preserving reduction is proved or tested here.

Examples
--------
Two modules that each tick once: four states, three with the reduction (the two orders of
independent, invisible ticks meet):

>>> from protocol.automaton import Automaton, Start, Tick, stay
>>> from protocol.checker import always, check
>>> from protocol.checker.properties import Reads
>>> from protocol.system import System
>>> from protocol.topology import Topology
>>> class Once(Automaton[int]):
...     def initial(self): return 0
...     def step(self, state, event):
...         return stay(1 if isinstance(event, Tick) else state)
>>> two = System(Topology.parse("n=2"), Once())
>>> prop = always("anything", lambda v: True, reads=Reads())
>>> check(two, [prop]).states, check(two, [prop], reduction="por").states
(4, 3)
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from protocol.checker.footprints import (
    Footprint,
    Token,
    Transition,
    Vocabulary,
    everything,
    send_tokens,
    system_vocabulary,
    transition_of,
)
from protocol.checker.model import OVERFLOW, Action, ActionKind, Branches, Key, Successors
from protocol.checker.properties import Kind, Property
from protocol.network import Overflow
from protocol.slots import EMPTY

if TYPE_CHECKING:
    from protocol.system import System

__all__ = [
    "Footprint",
    "PartialOrder",
    "ReductionError",
    "Token",
    "Transition",
    "Vocabulary",
    "everything",
    "send_tokens",
    "system_vocabulary",
    "transition_of",
]


class ReductionError(ValueError):
    """The reduction cannot be applied soundly to this model or these properties."""


@dataclass
class Stats:
    """How often the reduction applied."""

    states: int = 0
    """States expanded."""
    reduced: int = 0
    """States expanded through an ample set."""
    proviso: int = 0
    """Candidate ample sets passed over by the cycle proviso."""
    visible: int = 0
    """Candidate ample sets passed over as visible (or overflowing)."""


class PartialOrder:
    """Ample sets for ``system`` and ``properties`` (see the module docstring).

    `reduce` gives the successors of a state through an ample set, or all of them;
    `protocol.checker.bfs.explore` applies the proviso (``proviso`` False drops it: only for
    the test that shows it is needed).
    """

    proviso: bool = True

    def __init__(self, system: Any, properties: Sequence[Property]) -> None:
        from protocol.system import System

        if not isinstance(system, System):
            raise ReductionError("partial-order reduction needs a System model")
        owner = next(c for c in type(system).__mro__ if "successors" in c.__dict__)
        if not system.has_plain_successors() and "por_vocabulary" not in owner.__dict__:
            raise ReductionError(
                f"{owner.__name__} changes the successors of a System but declares no "
                "footprints (por_vocabulary): partial-order reduction would be unsound"
            )
        live = [p.name for p in properties if p.kind.liveness]
        if live:
            raise ReductionError(
                "partial-order reduction preserves safety only (rolltrack check --safety-only, "
                "or --property NAME, leaves the rest out), not eventually/stabilises under weak "
                "fairness: " + ", ".join(repr(x) for x in live)
            )
        self.system: Any = system
        from protocol.checker.reduce import Abstracted

        self.mode = (
            "plain"
            if system.has_plain_successors()
            else "abstracted"
            if type(system).successors is Abstracted.successors
            else "successors"
        )
        self.properties = tuple(properties)
        self.vocab: Vocabulary = system.por_vocabulary()
        self.names = list(self.vocab.footprints)
        index = {t: i for i, t in enumerate(self.names)}
        self.index = index
        fps = [self.vocab.footprints[t] for t in self.names]
        self.dependents: list[tuple[int, ...]] = [
            tuple(j for j, g in enumerate(fps) if self.dependent(i, j, f, g))
            for i, f in enumerate(fps)
        ]
        writers: dict[Token, list[int]] = {}
        for j, g in enumerate(fps):
            for tok in g.writes:
                writers.setdefault(tok, []).append(j)
        self.writers = {tok: tuple(js) for tok, js in writers.items()}
        self.enablers: list[tuple[int, ...] | None] = []
        for t in self.names:
            guard = self.vocab.guards[t]
            self.enablers.append(None if guard is None else self._writers_of(guard))
        self.tick = index.get((ActionKind.TICK, -1))
        safety = [p for p in properties if p.kind in (Kind.ALWAYS, Kind.SOMETIMES)]
        self.blind = any(p.reads is None for p in safety)
        """Some property declares nothing it reads: every action is visible."""
        reads = [p.reads for p in safety if p.reads is not None]
        self.projections: list[Callable[[Any], Hashable]] = [
            r.modules for r in reads if r.modules is not None
        ]
        self.reads_channels = any(r.channels for r in reads)
        self.message_projections: list[Callable[[Any], Hashable]] = [
            r.messages for r in reads if r.messages is not None
        ]
        self.reads_topology = any(r.topology for r in reads)
        self.reads_environment = any(r.environment for r in reads)
        self._seen: dict[tuple[int, int], bool] = {}
        self._candidates: dict[Hashable, list[tuple[int, ...]]] = {}
        self.stats = Stats()

    # -- the relation (overridden by the tests' mutants) ------------------------------------
    def dependent(self, i: int, j: int, f: Footprint, g: Footprint) -> bool:
        """Whether transitions ``i`` and ``j`` (footprints ``f``, ``g``) are dependent."""
        return i == j or f.dependent(g)

    def _writers_of(self, tokens: frozenset[Token]) -> tuple[int, ...]:
        return tuple(sorted({j for tok in tokens for j in self.writers.get(tok, ())}))

    # -- ample sets --------------------------------------------------------------------------
    def reduce(
        self, key: Key, admissible: Callable[[Successors], bool] | None = None
    ) -> tuple[Successors, bool]:
        """The successors of ``key`` through an ample set (True), or all of them (False).

        ``admissible`` is the explorer's proviso: candidates it rejects are passed over
        (counted in ``stats.proviso``) for the next one, and if none is left, all successors.
        """
        self.stats.states += 1
        system = self.system
        vec = system.decode(key)
        full: dict[Action, Branches] | None = None
        if self.mode == "successors":  # a subclass's own successors: computed once
            listed = system.successors(key)
            full = dict(listed)
            enabled = [a for a, _ in listed]
        else:
            enabled = system.plain_actions(vec)
        groups: dict[int, list[Action]] = {}
        unknown = False
        for a in enabled:
            t = self.index.get(transition_of(a))
            if t is None:  # an action without a footprint: nothing is known to commute
                unknown = True
                break
            groups.setdefault(t, []).append(a)
        if len(groups) >= 2 and not self.blind and not unknown:
            overdue = -1
            if self.tick is not None and self.tick not in groups:
                overdue = self._overdue(vec)
            signature = (tuple(groups), overdue)
            candidates = self._candidates.get(signature)
            if candidates is None:
                candidates = self._candidates[signature] = self._ample_sets(groups, overdue)
            for cand in candidates:
                succ: list[tuple[Action, Branches]] = []
                for t in cand:
                    for a in groups[t]:
                        raw = full[a] if full is not None else system.plain_next(vec, a)
                        if self.visible(vec, a, raw):
                            break
                        succ.append((a, raw))
                    else:
                        continue
                    break
                else:
                    if self.mode == "abstracted":
                        succ = [(a, system.represent_all(b)) for a, b in succ]
                    if admissible is None or admissible(succ):
                        self.stats.reduced += 1
                        return succ, True
                    self.stats.proviso += 1
                    continue
                self.stats.visible += 1
        if full is not None:
            return listed, False
        return system.successors(key), False

    def _overdue(self, vec: list[int]) -> int:
        """A channel holding a message at its deadline (what keeps the global tick off)."""
        s = self.system
        for c in range(s.channels):
            cid = vec[s.n + c]
            if cid != EMPTY and s.steps.aged(cid) < 0:
                return c
        return -1

    def _ample_sets(self, groups: dict[int, list[Action]], overdue: int) -> list[tuple[int, ...]]:
        """Every proper ample set (as enabled transitions), smallest first, one per seed."""
        enabled = set(groups)
        found: dict[tuple[int, ...], None] = {}
        for seed in groups:
            stubborn = {seed}
            work = [seed]
            while work and not enabled <= stubborn:
                t = work.pop()
                if t in enabled:
                    more: Sequence[int] = self.dependents[t]
                else:
                    enablers = self.enablers[t]
                    if enablers is None:  # the global tick, kept off by an overdue message
                        head = self.writers.get(("h", overdue), ()) if overdue >= 0 else None
                        more = range(len(self.names)) if head is None else head
                    else:
                        more = enablers
                for u in more:
                    if u not in stubborn:
                        stubborn.add(u)
                        work.append(u)
            ample = tuple(t for t in groups if t in stubborn)
            if len(ample) < len(groups):
                found[ample] = None
        return sorted(found, key=lambda c: sum(len(groups[t]) for t in c))

    # -- visibility --------------------------------------------------------------------------
    def visible(self, vec: list[int], action: Action, branches: Branches) -> bool:
        """Whether an outcome of ``action`` changes what a property reads, or overflows."""
        s = self.system
        n, mask_slot, budget_slot = s.n, s.layout.mask_slot, s.layout.budget_slot
        for _, k in branches:
            if k == OVERFLOW:
                return True
            w = s.decode(k)
            for i, (x, y) in enumerate(zip(vec, w, strict=True)):
                if x == y:
                    continue
                if i < n:
                    if self._module_visible(x, y):
                        return True
                elif i < mask_slot:
                    if self.reads_channels or self._channel_visible(x, y):
                        return True
                elif i < budget_slot:
                    if self.reads_topology:
                        return True
                elif self.reads_environment:
                    return True
        return False

    def _channel_visible(self, before: int, after: int) -> bool:
        """Whether a message taken or added (as multisets) has a value a property reads."""
        if not self.message_projections:
            return False
        key = (-1 - before, after)
        found = self._seen.get(key)
        if found is None:
            s = self.system
            timed = s.network.timed
            old = Counter(e[0] if timed else e for e in s.contents.values[before])
            new = Counter(e[0] if timed else e for e in s.contents.values[after])
            moved = (old - new) + (new - old)
            found = any(
                f(s.messages.values[mid]) is not None
                for mid in moved
                for f in self.message_projections
            )
            self._seen[key] = found
        return found

    def _module_visible(self, before: int, after: int) -> bool:
        key = (before, after)
        found = self._seen.get(key)
        if found is None:
            values = self.system.states.values
            found = any(f(values[before]) != f(values[after]) for f in self.projections)
            self._seen[key] = found
        return found


def capacity_note(system: System) -> str:
    """How the channels' capacity enters the footprints (for reports)."""
    net = system.network
    if net.capacity is None:
        return "unbounded channels: a delivery and a send on one channel commute"
    how = "overflow fails" if net.overflow is Overflow.FAIL else "a full channel drops"
    return f"capacity {net.capacity} ({how}): a delivery and a send on one channel conflict"
