"""Exhaustive breadth-first exploration with deduplication, bounds and shortest traces.

`explore` builds the `StateGraph` of a model (optionally quotiented by a `Symmetry`),
evaluating safety properties as states are found, so the first violation found is at the
smallest depth: its trace is a shortest counterexample. `check` adds liveness (strongly
connected components under weak fairness) and returns a `Result`.
"""

from __future__ import annotations

import resource
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from protocol.checker.graph import StateGraph
from protocol.checker.model import OVERFLOW, Key, Model, Successors
from protocol.checker.por import PartialOrder
from protocol.checker.properties import Kind, Property
from protocol.checker.symmetry import Symmetry, SymmetryError
from protocol.checker.trace import Trace, trace_to
from protocol.guard import Guard, Interrupted, interrupted, poll

__all__ = ["Bounds", "Discovery", "Exploration", "Result", "explore"]

SYMMETRY_CHECKS = 2000
"""Visited states on which every property is compared across the whole orbit (then 1 in 97)."""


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
) -> Exploration:
    """Breadth-first search of ``model``; safety properties are decided on the way.

    With ``reduction`` (a `protocol.checker.por.PartialOrder` of ``model``), states are
    expanded through its ample sets under the BFS cycle proviso: an ample set is taken only
    if none of its next states is the state itself or one found before it (numbered no
    later, so already expanded); otherwise the state is expanded fully.

    ``fast`` (default) takes the model's ``next_keys`` when it has one and nothing needs
    actions or probabilities (no edges kept, no reduction): the same states and counts.

    A bound (``bounds``, or a budget of the `protocol.guard.Guard` in force) stops the search
    with an incomplete exploration; Ctrl-C raises `protocol.guard.Interrupted` carrying it.
    """
    props = tuple(properties)
    keep_edges = any(p.kind.liveness for p in props) if edges is None else edges
    graph = StateGraph(edges=keep_edges)
    canon: Callable[[Key], Key] = symmetry.canonical if symmetry else (lambda k: k)
    run = _Run(model, props, graph, symmetry, reduction, fast=fast)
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
                and i % 256 == 0
                and time.perf_counter() - start > bounds.max_seconds
            ):
                stopped = "max_seconds"
                break
            transitions += run.expand(i, canon)
            if i % 4096 == 0:
                if progress is not None:
                    progress(i, len(graph))
                stopped = poll(i, len(graph), unit="states")
                if stopped is None and memory is not None:
                    stopped = memory.exceeded()
                if stopped is not None:
                    break
            i += 1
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
    )
    if stopped == "interrupted":
        raise Interrupted(exploration)
    return exploration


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
        self.discoveries: dict[str, Discovery] = {}
        self.labels = {
            p.name: bytearray() for p in props if p.kind.liveness or p.kind is Kind.DEADLOCK
        }
        self.safety = [p for p in props if p.kind in (Kind.ALWAYS, Kind.SOMETIMES)]
        self.labelled = [p for p in props if p.name in self.labels]
        self.stores = [(p, self.labels[p.name]) for p in self.labelled]
        self.pending = list(self.safety)  # safety properties not yet decided
        self.terminal: list[int] = []

    def label(self, i: int) -> None:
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
        """Store the next keys of state ``i`` (the fast path: no edges are kept)."""
        graph = self.graph
        index, keys, parents = graph.index, graph.keys, graph.parent
        if not nexts and graph.keys[i] != OVERFLOW:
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
        index, sym = graph.index, self.symmetry
        keys, parents = graph.keys, graph.parent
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
                    j = index.get(nxt)
                    if j is None:
                        j = index[nxt] = len(keys)
                        keys.append(nxt)
                        parents.append(i)
                        self.label(j)
                    if keep:
                        graph.add_edge(j, ordinal, cls, p, env)
                count += len(branches)
        if keep:
            graph.close_state()
        return count
