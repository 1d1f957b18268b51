"""Exhaustive breadth-first exploration with deduplication, bounds and shortest traces.

`explore` builds the `StateGraph` of a model (optionally quotiented by a `Symmetry`),
evaluating safety properties as states are found, so the first violation found is at the
smallest depth: its trace is a shortest counterexample. `check` adds liveness (strongly
connected components under weak fairness) and returns a `Result`.
"""

from __future__ import annotations

import resource
import time
from bisect import bisect_right
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from protocol.checker.frontier import CHUNK as FRONTIER_CHUNK
from protocol.checker.frontier import CORES, CoreError, Frontier, refusal
from protocol.checker.frontier_labels import ReadsError
from protocol.checker.frontier_tables import TableLimitError
from protocol.checker.graph import EdgeColumns, StateGraph
from protocol.checker.model import OVERFLOW, Key, Model, Successors
from protocol.checker.por import PartialOrder
from protocol.checker.properties import Kind, Property
from protocol.checker.store import FlatStore, ObjectStore
from protocol.checker.symmetry import Symmetry, SymmetryError
from protocol.checker.trace import Trace, trace_to
from protocol.guard import Guard, Interrupted, interrupted, poll

__all__ = ["Bounds", "Discovery", "Exploration", "Result", "explore"]

SYMMETRY_CHECKS = 2000
"""Visited states on which every property is compared across the whole orbit (then 1 in 97)."""

STORE = "flat"
"""The state store `explore` uses unless told (`protocol.checker.store`: ``flat``, ``object``)."""

CHUNK = 2048
"""States expanded together with the flat store (aligned runs of the BFS queue, never across
a level): their next keys are looked up in one batch."""

CORE = "auto"
"""The core `explore` uses unless told (`protocol.checker.frontier.CORES`): ``auto`` takes
the numpy core (`protocol.checker.frontier`) where it applies, else the Python one."""


@dataclass(frozen=True)
class Bounds:
    """Limits on an exploration; hitting one makes the result incomplete."""

    max_states: int | None = None
    max_depth: int | None = None
    max_seconds: float | None = None
    max_memory_mb: float | None = None
    """Resident memory of the process, MB (also bounded by the guard in force: `protocol.guard`)."""


@dataclass
class Discovery:
    """What the checker concluded about one property."""

    name: str
    kind: Kind
    status: str  # "holds", "violated", "witnessed", "unknown"
    trace: Trace | None = None
    detail: str = ""

    @property
    def ok(self) -> bool:
        return self.status in ("holds", "witnessed")


@dataclass
class Exploration:
    """The explored graph plus the statistics and safety discoveries found on the way."""

    model: Model
    graph: StateGraph
    properties: tuple[Property, ...]
    symmetry: Symmetry | None
    complete: bool
    stopped: str | None
    depth: int
    transitions: int
    seconds: float
    discoveries: dict[str, Discovery] = field(default_factory=dict)
    labels: dict[str, bytearray] = field(default_factory=dict)
    terminal: list[int] = field(default_factory=list)
    reduction: PartialOrder | None = None
    core: str = "python"
    """The core that expanded the states: ``python`` or ``numpy``."""


@dataclass
class Result:
    """Everything a check reports."""

    states: int
    transitions: int
    depth: int
    seconds: float
    complete: bool
    stopped: str | None
    peak_rss_mb: float
    stored_bytes: int
    symmetry_order: int
    discoveries: dict[str, Discovery]
    exploration: Exploration | None = None

    @property
    def states_per_second(self) -> float:
        return self.states / self.seconds if self.seconds > 0 else float("inf")

    @property
    def bytes_per_state(self) -> float:
        return self.stored_bytes / max(1, self.states)

    @property
    def ok(self) -> bool:
        return all(d.ok for d in self.discoveries.values())

    @property
    def violations(self) -> list[Discovery]:
        return [d for d in self.discoveries.values() if d.status == "violated"]

    def summary(self) -> dict[str, Any]:
        return {
            "states": self.states,
            "transitions": self.transitions,
            "depth": self.depth,
            "seconds": round(self.seconds, 3),
            "states_per_second": round(self.states_per_second),
            "complete": self.complete,
            "stopped": self.stopped,
            "peak_rss_mb": round(self.peak_rss_mb, 1),
            "bytes_per_state": round(self.bytes_per_state, 1),
            "symmetry_order": self.symmetry_order,
            "properties": {
                d.name: {
                    "kind": d.kind.value,
                    "status": d.status,
                    "detail": d.detail,
                    "trace_length": len(d.trace) if d.trace else None,
                }
                for d in self.discoveries.values()
            },
        }


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def explore(
    model: Model,
    properties: Sequence[Property] = (),
    *,
    bounds: Bounds = Bounds(),
    symmetry: Symmetry | None = None,
    edges: bool | None = None,
    progress: Callable[[int, int], None] | None = None,
    reduction: PartialOrder | None = None,
    fast: bool = True,
    store: str | None = None,
    core: str | None = None,
) -> Exploration:
    """Breadth-first search of ``model``; safety properties are decided on the way.

    With ``reduction`` (a `protocol.checker.por.PartialOrder` of ``model``), states are
    expanded through its ample sets under the BFS cycle proviso: an ample set is taken only
    if none of its next states is the state itself or one found before it (numbered no
    later, so already expanded); otherwise the state is expanded fully.

    ``fast`` (default) takes the model's ``next_keys`` when it has one and nothing needs
    actions or probabilities (no edges kept, no reduction): the same states and counts.

    ``store`` names where visited states are kept (default `STORE`): ``"object"`` (a dict of
    keys) or ``"flat"`` (`protocol.checker.store.FlatStore`: one byte array and an integer
    hash index). Both number states alike, so everything found is the same; with ``"flat"``
    the search (but through a ``reduction``) expands runs of `CHUNK` states at once and looks
    their next keys up in one batch, and a ``max_states`` bound still stops before the same
    state.

    ``core`` (default `CORE`; `protocol.checker.frontier.CORES`) says how runs are expanded:
    ``python`` a state at a time, ``numpy`` a run at once as arrays
    (`protocol.checker.frontier`: plain `System` models on the safety fast path with the flat
    store; anything else is refused with a `protocol.checker.frontier.CoreError` naming the
    field), ``auto`` numpy where it applies. Both give the same ids, parents, labels,
    transitions, depth and discoveries (`Exploration.core` says which ran); under symmetry
    the same orbits, counts and verdicts, their order and representatives may differ.

    A bound (``bounds``, or a budget of the `protocol.guard.Guard` in force) stops the search
    with an incomplete exploration; Ctrl-C raises `protocol.guard.Interrupted` carrying it.
    """
    props = tuple(properties)
    keep_edges = any(p.kind.liveness for p in props) if edges is None else edges
    graph = StateGraph(edges=keep_edges, store=STORE if store is None else store)
    canon: Callable[[Key], Key] = symmetry.canonical if symmetry else (lambda k: k)
    run = _Run(
        model,
        props,
        graph,
        symmetry,
        reduction,
        fast=fast,
        numpy_core=_numpy_core(
            model, core, graph=graph, symmetry=symmetry, reduction=reduction, fast=fast
        ),
        fallback=(CORE if core is None else core) == "auto",
    )
    start = time.perf_counter()
    for p, key in model.initial():
        i, new = graph.add(canon(key), -1)
        graph.initial.append((p, i))
        if new:
            run.label(i)
    # Levels of the BFS: states of depth d are expanded only while d < max_depth, so every
    # state found lies within max_depth steps of an initial state.
    level_end, level, transitions, stopped = len(graph), 0, 0, None
    memory = Guard(max_memory_mb=bounds.max_memory_mb) if bounds.max_memory_mb else None
    i = 0
    try:
        while i < len(graph):
            if i == level_end:
                level += 1
                level_end = len(graph)
            if bounds.max_depth is not None and level >= bounds.max_depth:
                stopped = "max_depth"
                break
            if bounds.max_states is not None and len(graph) >= bounds.max_states:
                stopped = "max_states"
                break
            if (
                bounds.max_seconds is not None
                and (i % 256 == 0 or run.batched)
                and time.perf_counter() - start > bounds.max_seconds
            ):
                stopped = "max_seconds"
                break
            if run.batched:
                end = min(level_end, (i // run.chunk + 1) * run.chunk)
                done, count = run.expand_run(i, end, canon, bounds.max_states)
            else:
                end = done = i + 1
                count = run.expand(i, canon)
            transitions += count
            if done < end:
                stopped = "max_states"
                break
            if (end - 1) // 4096 > (i - 1) // 4096:  # expanded a multiple of 4096
                stopped = _poll(end - 1, len(graph), progress, memory)
                if stopped is not None:
                    break
            i = end
    except KeyboardInterrupt:
        interrupted()
        stopped = "interrupted"
    depth = level + (1 if len(graph) > level_end else 0)
    exploration = Exploration(
        model,
        graph,
        props,
        symmetry,
        complete=stopped is None,
        stopped=stopped,
        depth=depth,
        transitions=transitions,
        seconds=time.perf_counter() - start,
        discoveries=run.discoveries,
        labels=run.labels,
        terminal=run.terminal,
        reduction=reduction,
        core="numpy" if run.frontier is not None else "python",
    )
    if stopped == "interrupted":
        raise Interrupted(exploration)
    return exploration


def _numpy_core(
    model: Model,
    core: str | None,
    *,
    graph: StateGraph,
    symmetry: Symmetry | None,
    reduction: PartialOrder | None,
    fast: bool,
) -> bool:
    """Whether the numpy core expands this exploration (``core`` None: `CORE`); `CoreError`
    when ``core`` is ``numpy`` and it cannot, or ``core`` is no core."""
    name = CORE if core is None else core
    if name not in CORES:
        raise CoreError(f"`core` must be one of {', '.join(CORES)}, got {name!r}")
    if name == "python":
        return False
    why = refusal(
        model,
        store=graph.store.name,
        symmetry=symmetry is not None,
        reduction=reduction is not None,
        edges=graph.keep_edges,
        fast=fast,
    )
    if why is not None and name == "numpy":
        raise CoreError(why)
    return why is None


def _poll(
    done: int, total: int, progress: Callable[[int, int], None] | None, memory: Guard | None
) -> str | None:
    """Report progress; the budget that ran out (of the guard in force, or ``memory``)."""
    if progress is not None:
        progress(done, total)
    stopped = poll(done, total, unit="states")
    if stopped is None and memory is not None:
        stopped = memory.exceeded()
    return stopped


class _Run:
    """The per-state work of one exploration: labelling, safety verdicts, edge recording."""

    def __init__(
        self,
        model: Model,
        props: tuple[Property, ...],
        graph: StateGraph,
        symmetry: Symmetry | None,
        reduction: PartialOrder | None = None,
        *,
        fast: bool = True,
        numpy_core: bool = False,
        fallback: bool = False,
    ) -> None:
        self.model, self.props, self.graph, self.symmetry = model, props, graph, symmetry
        self.por = reduction
        # The safety fast path: next keys only (no actions, no probabilities) when nothing
        # needs the edges and the model offers them (`protocol.system.System.next_keys`).
        # Looked up on the class: a wrapper (`protocol.checker.reduce.Scheduled`) that delegates
        # unknown attributes must not lend its model's unrestricted next keys.
        found = model.next_keys if hasattr(type(model), "next_keys") else None  # type: ignore[attr-defined]
        usable = fast and reduction is None and not graph.keep_edges
        self.fast: Callable[[Key], list[Key] | None] | None = found if usable else None
        self.flat = graph.store if isinstance(graph.store, FlatStore) else None
        self.objects = graph.store if isinstance(graph.store, ObjectStore) else None
        # The flat store expands runs of states and looks their next keys up in a batch,
        # except through a reduction (its proviso asks for ids one key at a time).
        self.batched = self.flat is not None and reduction is None
        self.chunk = CHUNK
        self.discoveries: dict[str, Discovery] = {}
        self.labels = {
            p.name: bytearray() for p in props if p.kind.liveness or p.kind is Kind.DEADLOCK
        }
        self.safety = [p for p in props if p.kind in (Kind.ALWAYS, Kind.SOMETIMES)]
        self.labelled = [p for p in props if p.name in self.labels]
        self.stores = [(p, self.labels[p.name]) for p in self.labelled]
        self.pending = list(self.safety)  # safety properties not yet decided
        self.terminal: list[int] = []
        # With edges, how many fairness classes and probabilities are numbered after each
        # state of the run being collected (a bounded run forgets those of states it drops).
        self.numbered: list[tuple[int, int]] = []
        # The numpy core (`protocol.checker.frontier`) expands runs as arrays.
        self.frontier: Frontier | None = None
        if numpy_core and self.flat is not None:
            self.frontier = Frontier(
                model, self.flat, self.label, self.label_batch, self.terminal, symmetry=symmetry
            )
            self.chunk = FRONTIER_CHUNK
        self.fallback = fallback  # core auto: the Python core when a numpy table cannot grow

    def label(self, i: int, key: Key | None = None) -> None:
        if key is None:
            key = self.graph.keys[i]
        if key == OVERFLOW:
            if "channel capacity" not in self.discoveries:
                self.discoveries["channel capacity"] = Discovery(
                    "channel capacity",
                    Kind.ALWAYS,
                    "violated",
                    trace_to(self.model, self.graph, i, self.symmetry),
                    "a send found its channel full (raise the capacity or use drop-on-full)",
                )
            for p in self.labelled:
                self.labels[p.name].append(1)
            return
        view = self.model.view(key)
        if self.symmetry is not None and (i < SYMMETRY_CHECKS or i % 97 == 0):
            self._check_symmetric(key, view)
        for p in self.pending:
            holds = bool(p.predicate(view))
            if holds == (p.kind is Kind.ALWAYS):
                continue
            self.pending = [q for q in self.pending if q is not p]
            if p.kind is Kind.ALWAYS:
                self.discoveries[p.name] = Discovery(
                    p.name, p.kind, "violated", trace_to(self.model, self.graph, i, self.symmetry)
                )
            elif p.kind is Kind.SOMETIMES and holds:
                self.discoveries[p.name] = Discovery(
                    p.name, p.kind, "witnessed", trace_to(self.model, self.graph, i, self.symmetry)
                )
        for p, store in self.stores:
            store.append(bool(p.predicate(view)))

    def label_batch(
        self,
        first: int,
        values: Callable[[Property], npt.NDArray[np.bool_]],
        keys: Callable[[int], Key],
        count: int,
    ) -> None:
        """Label the ``count`` states from ``first`` on at once (the numpy core's: flat keys,
        none `OVERFLOW`), given each property's values on them, ``values(p)``, and the key of
        the k-th, ``keys(k)``: the discoveries (in the order of their states), labels and
        symmetry checks `label` gives state by state."""
        if self.symmetry is not None:
            for i in range(first, first + count):
                if i < SYMMETRY_CHECKS or i % 97 == 0:
                    key = keys(i - first)
                    self._check_symmetric(key, self.model.view(key))
        found: list[tuple[int, int, Property]] = []
        for rank, p in enumerate(self.pending):
            try:
                hit = np.flatnonzero(values(p) != (p.kind is Kind.ALWAYS))
            except ReadsError:
                raise
            except Exception:
                # It raised on some state: the Python core evaluates it only up to the state
                # that decides it, so it raises only if it raises before that one.
                hit = self._deciding(p, keys, count)
            if hit.size:
                found.append((int(hit[0]), rank, p))
        for at, _, p in sorted(found, key=lambda f: (f[0], f[1])):
            self.pending = [q for q in self.pending if q is not p]
            status = "violated" if p.kind is Kind.ALWAYS else "witnessed"
            trace = trace_to(self.model, self.graph, first + at, self.symmetry)
            self.discoveries[p.name] = Discovery(p.name, p.kind, status, trace)
        for p, store in self.stores:
            store.extend(values(p).astype(np.uint8).tobytes())

    def _deciding(
        self, prop: Property, keys: Callable[[int], Key], count: int
    ) -> npt.NDArray[np.int64]:
        """The first of ``count`` states (keys ``keys(k)``) that decides ``prop``, evaluated
        one by one as `label` does (none: empty)."""
        for k in range(count):
            if bool(prop.predicate(self.model.view(keys(k)))) != (prop.kind is Kind.ALWAYS):
                return np.array([k], dtype=np.int64)
        return np.zeros(0, dtype=np.int64)

    def _check_symmetric(self, key: Key, view: Any) -> None:
        assert self.symmetry is not None
        for g in range(1, self.symmetry.order):
            other = self.model.view(self.symmetry.apply(key, g))
            for p in self.props:
                if p(view) != p(other):
                    raise SymmetryError(
                        f"property {p.name!r} tells apart two states that differ only by the "
                        f"automorphism {list(self.symmetry.perms[g])}: "
                        "symmetry reduction would be unsound"
                    )

    def _ample(self, i: int, key: Key, canon: Callable[[Key], Key]) -> Successors:
        """The successors of state ``i`` through an ample set that passes the proviso."""
        assert self.por is not None
        index = self.graph.index

        def later(successors: Successors) -> bool:
            # No next state is state i itself or one found before it (so expanded already).
            for _, branches in successors:
                for _, raw in branches:
                    j = index.get(canon(raw))
                    if j is not None and j <= i:
                        return False
            return True

        successors, _ = self.por.reduce(key, later if self.por.proviso else None)
        return successors

    def _add_all(self, i: int, nexts: list[Key], canon: Callable[[Key], Key]) -> int:
        """Store the next keys of state ``i`` (the fast path: no edges are kept), in the object
        store (the flat one takes runs of states: `expand_run`)."""
        assert self.objects is not None
        index, keys, parents = self.objects.index, self.objects.keys, self.objects.parent
        if not nexts and keys[i] != OVERFLOW:
            self.terminal.append(i)
        sym = self.symmetry is not None
        for raw in nexts:
            nxt = canon(raw) if sym else raw
            if nxt not in index:
                index[nxt] = len(keys)
                keys.append(nxt)
                parents.append(i)
                self.label(len(keys) - 1)
        return len(nexts)

    def expand_run(
        self, i: int, end: int, canon: Callable[[Key], Key], max_states: int | None
    ) -> tuple[int, int]:
        """Expand states ``i .. end - 1`` (flat store), their next keys looked up at once.

        The same as expanding them one by one: new states get the ids, parents and labels
        (in that order) the one-at-a-time search gives them, edges (when kept) the same
        targets, ordinals, classes and probabilities, and under ``max_states`` the run stops
        before the first state that search would not expand. Returns how far it got (``end``
        unless stopped) and the transitions counted.
        """
        assert self.flat is not None
        if self.frontier is not None and self.flat.width == self.frontier.width:
            try:
                return self.frontier.expand_run(i, end, max_states)
            except KeyboardInterrupt:
                for label in self.labels.values():
                    del label[len(self.flat) :]
                raise
            except TableLimitError:  # raised before the run stored anything
                if not self.fallback:
                    raise
                self.frontier, self.chunk = None, CHUNK
        store = self.flat
        candidates, ends, edges, stuck = self._collect(i, end, canon)
        found = store.find_many(candidates)
        missing = np.flatnonzero(found < 0)
        new_keys: list[Key] = []
        new_parents: list[int] = []
        if missing.size:
            at = missing.tolist()
            missed = [candidates[m] for m in at]
            # The first occurrence of each missed key, in order, and the state it came from.
            first = dict(zip(reversed(missed), reversed(at), strict=True))
            order = np.sort(np.fromiter(first.values(), np.int64, len(first)))
            new_keys = [candidates[m] for m in order.tolist()]
            owners = np.searchsorted(np.asarray(ends, dtype=np.int64), order, side="right")
            new_parents = (owners + i).tolist()
        done = end
        if max_states is not None and len(store) + len(new_keys) >= max_states:
            # The one-at-a-time search stops before the first state s with len(graph) >=
            # max_states: s is one past the parent of the new state that fills the room,
            # and every state found by the states before s stays.
            room = max_states - len(store)
            done = min(end, new_parents[room - 1] + 1)
            kept = bisect_right(new_parents, done - 1)
            new_keys, new_parents = new_keys[:kept], new_parents[:kept]
        if done < end and self.graph.keep_edges:  # classes numbered as far as the search went
            self.graph.forget_numbers(*self.numbered[done - i - 1])
        first_id = j = store.extend(new_keys, new_parents)
        try:
            for j, key in enumerate(new_keys, first_id):
                self.label(j, key)
        except KeyboardInterrupt:
            store.truncate(j)  # keep only labelled states
            for label in self.labels.values():
                del label[j:]
            raise
        self.terminal.extend(s for s in stuck if s < done)
        count = ends[done - i - 1]
        if self.graph.keep_edges:
            targets = found.tolist()
            ids = {key: n for n, key in enumerate(new_keys, first_id)}
            for m in missing.tolist():
                if m < count:  # a target of a state expanded: found by it or before
                    targets[m] = ids[candidates[m]]
            self.graph.add_edges(targets, edges, ends[: done - i])
        return done, count

    def _collect(
        self, i: int, end: int, canon: Callable[[Key], Key]
    ) -> tuple[list[Key], list[int], EdgeColumns, list[int]]:
        """The next keys of states ``i .. end - 1`` end to end; ``ends[k]``, how many states
        ``i .. i + k`` have; when edges are kept, their columns (ints only: nothing the
        collector must visit is held across the run); the states with no successor."""
        assert self.flat is not None
        fast, model, graph = self.fast, self.model, self.graph
        sym, keep = self.symmetry is not None, graph.keep_edges
        uniform = self.flat.uniform  # every stored key is bytes: none is OVERFLOW
        candidates: list[Key] = []
        ends: list[int] = []
        add, mark = candidates.extend, ends.append  # no list per state outlives its state
        ordinals: list[int] = []
        classes: list[int] = []
        pids: list[int] = []
        envs = bytearray()
        prob_id = graph.prob_id
        self.numbered = []
        stuck: list[int] = []
        for s, key in enumerate(self.flat.keys_between(i, end), i):
            if not uniform and key == OVERFLOW:
                mark(len(candidates))
                if keep:
                    self.numbered.append((len(graph.class_values), len(graph.prob_values)))
                continue
            nexts = None if fast is None else fast(key)
            if nexts is None:  # every branch of every action, in order
                successors = model.successors(key)
                if not successors:
                    stuck.append(s)
                nexts = [raw for _, branches in successors for _, raw in branches]
                if keep:
                    for ordinal, (action, branches) in enumerate(successors):
                        cls = graph.class_id(model.fairness(key, action))
                        env = model.environmental(action)
                        k = len(branches)
                        ordinals += [ordinal] * k
                        classes += [cls] * k
                        pids += [prob_id(p) for p, _ in branches]
                        envs += b"\x01" * k if env else bytes(k)
            elif not nexts:
                stuck.append(s)
            add(map(canon, nexts) if sym else nexts)
            mark(len(candidates))
            if keep:
                self.numbered.append((len(graph.class_values), len(graph.prob_values)))
        return candidates, ends, (ordinals, classes, pids, envs), stuck

    def expand(self, i: int, canon: Callable[[Key], Key]) -> int:
        if self.fast is not None:
            key = self.graph.keys[i]
            nexts = self.fast(key) if key != OVERFLOW else []
            if nexts is not None:
                return self._add_all(i, nexts, canon)
        graph, model = self.graph, self.model
        key = graph.keys[i]
        count = 0
        keep = graph.keep_edges
        sym, objects = self.symmetry, self.objects
        if key != OVERFLOW:
            successors = model.successors(key) if self.por is None else self._ample(i, key, canon)
            if not successors:
                self.terminal.append(i)
            for ordinal, (action, branches) in enumerate(successors):
                if keep:
                    cls = graph.class_id(model.fairness(key, action))
                    env = model.environmental(action)
                for p, raw in branches:
                    nxt = raw if sym is None else canon(raw)
                    if objects is None:
                        j, new = graph.store.add(nxt, i)
                        if new:
                            self.label(j, nxt)
                    else:
                        found = objects.index.get(nxt)
                        if found is None:
                            j = objects.index[nxt] = len(objects.keys)
                            objects.keys.append(nxt)
                            objects.parent.append(i)
                            self.label(j)
                        else:
                            j = found
                    if keep:
                        graph.add_edge(j, ordinal, cls, p, env)
                count += len(branches)
        if keep:
            graph.close_state()
        return count
