"""Liveness under weak fairness: fair strongly connected components, reported as real lassos.

Weak fairness for an action class ``a`` is ``GF(not enabled(a) or taken(a))``: a generalised
Büchi condition with one acceptance set per class. A strongly connected component ``C``
therefore carries a fair run exactly when it has a cycle (or is a state with no successors,
where the run stutters for ever) and every class enabled in *all* states of ``C`` is taken by
an edge inside ``C``. No recursion on sub-components is needed (that is strong fairness).

- ``eventually P`` fails iff a fair component lies in the part of the graph reachable from an
  initial state through ``not P`` states only;
- ``stabilises P`` fails iff some reachable fair component contains a ``not P`` state.

Under symmetry reduction the stored graph is a quotient, on which fairness cannot be judged
(a class enabled in every orbit need not be the same real class in every state, which is
where TLC's liveness-with-symmetry goes wrong). Each non-trivial quotient component is
therefore *lifted*: the real states of its orbits are generated from a real state reached by
replaying the stem, and fairness is judged on the real component. The answer is exact.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Hashable, Iterable
from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from protocol.checker.bfs import Discovery, Exploration
from protocol.checker.graph import NONE_CLASS
from protocol.checker.model import Key, Model
from protocol.checker.properties import Kind, Property
from protocol.checker.scc import bfs_path, strongly_connected
from protocol.checker.trace import Step, Trace, replay

__all__ = ["FILTER", "check_liveness"]

FILTER = True
"""Decide first, with every component found at once in numpy, whether the search for a fair
component could find one at all (`_may_fail`); the search (Tarjan in Python, in its order, so
its counterexamples are unchanged) runs only when it could. False: always search."""


@dataclass
class _Local:
    """A graph over ints with, per edge, its target, action ordinal and fairness class."""

    edges: Callable[[int], list[tuple[int, int, Hashable]]]  # (dst, ordinal, class or None)

    def succ(self, v: int) -> list[int]:
        return [w for w, _, _ in self.edges(v)]

    def enabled(self, v: int) -> set[Hashable]:
        return {c for _, _, c in self.edges(v) if c is not None}


def _fair(comp: list[int], g: _Local) -> tuple[bool, list[Hashable]]:
    """Whether ``comp`` carries a weakly fair run, and the classes its cycle must take."""
    inside = set(comp)
    always: set[Hashable] | None = None
    internal: set[Hashable] = set()
    has_cycle = False
    for v in comp:
        edges = g.edges(v)
        en = {c for _, _, c in edges if c is not None}
        always = en if always is None else always & en
        for w, _, c in edges:
            if w in inside:
                has_cycle = True
                if c is not None:
                    internal.add(c)
    if not has_cycle:
        stutter = len(comp) == 1 and not g.edges(comp[0])
        return stutter, []
    need = sorted(always or set(), key=repr)
    return all(c in internal for c in need), need


def _cycle(
    entry: int, comp: set[int], g: _Local, need: list[Hashable], visit: Iterable[int]
) -> list[tuple[int, int]]:
    """A cycle from ``entry`` inside ``comp`` taking each needed class and visiting ``visit``,
    as (node, ordinal of the action that leaves it) pairs; empty for a stuttering state."""
    if not g.edges(entry):
        return []
    hops: list[tuple[int, int]] = []
    cur = entry

    def walk_to(goal: Callable[[int], bool]) -> None:
        nonlocal cur
        path = bfs_path([cur], goal, g.succ, within=comp)
        assert path is not None, "a component is strongly connected"
        for a, b in itertools.pairwise(path):
            hops.append((a, next(o for w, o, _ in g.edges(a) if w == b)))
        cur = path[-1]

    for cls in need:
        src, ordinal, dst = next(
            (v, o, w) for v in comp for w, o, c in g.edges(v) if c == cls and w in comp
        )
        walk_to(src.__eq__)
        hops.append((src, ordinal))
        cur = dst
    for node in visit:
        walk_to(node.__eq__)
    if not hops:
        w, o = next((w, o) for w, o, _ in g.edges(entry) if w in comp)
        hops.append((entry, o))
        cur = w
    if cur != entry:
        walk_to(lambda v: v == entry)
    return hops


def _steps(
    model: Model, keys: Callable[[int], Key], hops: list[tuple[int, int]], end: int
) -> list[Step]:
    steps = []
    targets = [v for v, _ in hops[1:]] + [end]
    for (v, ordinal), w in zip(hops, targets, strict=True):
        action, branches = model.successors(keys(v))[ordinal]
        p = next(p for p, k in branches if k == keys(w))
        steps.append(Step(action, p, keys(w)))
    return steps


def check_liveness(exp: Exploration, prop: Property) -> Discovery:
    """Decide an ``eventually`` or ``stabilises`` property on a complete exploration."""
    if not exp.complete:
        return Discovery(
            prop.name, prop.kind, "unknown", detail=f"exploration stopped ({exp.stopped})"
        )
    graph, label = exp.graph, exp.labels[prop.name]
    classes = graph.class_values

    def stored(v: int) -> list[tuple[int, int, Hashable]]:
        return [
            (
                graph.edge_dst[e],
                graph.edge_action[e],
                None if graph.edge_class[e] == NONE_CLASS else classes[graph.edge_class[e]],
            )
            for e in graph.edges(v)
        ]

    quotient = _Local(stored)
    if prop.kind is Kind.EVENTUALLY:
        region = _reach(
            [i for _, i in graph.initial if not label[i]], quotient, lambda v: not label[v]
        )
    else:
        region = set(range(len(graph)))
    if FILTER and not _may_fail(exp, prop, region, quotient):
        return Discovery(prop.name, prop.kind, "holds")
    for comp in strongly_connected(region, quotient.succ):
        if prop.kind is Kind.STABILISES and all(label[v] for v in comp):
            continue
        if len(comp) == 1 and comp[0] not in quotient.succ(comp[0]) and quotient.edges(comp[0]):
            continue  # no cycle, not a deadlock
        trace = _lasso(exp, prop, comp, region, quotient)
        if trace is not None:
            what = "never holds" if prop.kind is Kind.EVENTUALLY else "keeps failing"
            return Discovery(
                prop.name, prop.kind, "violated", trace, f"a weakly fair run on which it {what}"
            )
    return Discovery(prop.name, prop.kind, "holds")


def _may_fail(exp: Exploration, prop: Property, region: set[int], quotient: _Local) -> bool:
    """Whether some component of ``region`` could carry the violation the search below looks
    for: the components found at once (`scipy.sparse.csgraph`, edges leaving the region
    ignored), each that the search would not pass over at sight judged as it judges it
    (`_fair`; under symmetry any such component counts, since fairness is judged on the
    lifted states). False means the search would find nothing: the property holds."""
    graph, label = exp.graph, exp.labels[prop.name]
    n = len(graph)
    start = np.frombuffer(graph.edge_start, dtype=np.int64)
    dst = np.frombuffer(graph.edge_dst, dtype=np.int64)
    src = np.repeat(np.arange(n, dtype=np.int64), np.diff(start))
    inside = np.zeros(n, dtype=bool)
    inside[np.fromiter(region, dtype=np.int64, count=len(region))] = True
    keep = (dst >= 0) & inside[src] & inside[np.maximum(dst, 0)]
    matrix = csr_matrix(
        (np.ones(int(keep.sum()), dtype=np.int8), (src[keep], dst[keep])), shape=(n, n)
    )
    _, comp = connected_components(matrix, directed=True, connection="strong")
    comp = np.where(inside, comp, -1)
    count = int(comp.max()) + 1
    size = np.bincount(comp[inside], minlength=count)
    looped = np.zeros(count, dtype=bool)
    looped[comp[src[keep & (src == dst)]]] = True
    dead = np.zeros(count, dtype=bool)
    dead[comp[inside & (np.diff(start) == 0)]] = True
    candidate = (size > 1) | looped | dead
    if prop.kind is Kind.STABILISES:
        failing = np.zeros(count, dtype=bool)
        failing[comp[inside & (np.frombuffer(bytes(label), dtype=np.uint8) == 0)]] = True
        candidate &= failing
    if not candidate.any():
        return False
    if exp.symmetry is not None:
        return True
    members = np.flatnonzero(candidate[comp] & inside)
    members = members[np.argsort(comp[members], kind="stable")]
    cuts = np.flatnonzero(np.diff(comp[members])) + 1
    return any(_fair(part.tolist(), quotient)[0] for part in np.split(members, cuts))


def _reach(starts: list[int], g: _Local, keep: Callable[[int], bool]) -> set[int]:
    seen = set(starts)
    todo = list(starts)
    while todo:
        v = todo.pop()
        for w in g.succ(v):
            if w not in seen and keep(w):
                seen.add(w)
                todo.append(w)
    return seen


def _lasso(
    exp: Exploration, prop: Property, comp: list[int], region: set[int], quotient: _Local
) -> Trace | None:
    """A real fair lasso through quotient component ``comp``, or None if it has none."""
    graph, model, sym = exp.graph, exp.model, exp.symmetry
    label = exp.labels[prop.name]
    inside = set(comp)
    if sym is None:
        # Judge fairness first: most components are not fair, and the stem to one costs a
        # search of the whole region and a replay.
        ok, need = _fair(comp, quotient)
        if not ok:
            return None
    stem = bfs_path(
        [i for _, i in graph.initial if i in region],
        lambda v: v in inside,
        quotient.succ,
        within=region,
    )
    assert stem is not None
    first = graph.keys[stem[0]]
    prob = next(p for p, j in graph.initial if j == stem[0])
    steps = [Step(None, prob, first), *replay(model, first, [graph.keys[v] for v in stem[1:]], sym)]
    entry_key = steps[-1].key
    if sym is None:
        bad = [] if prop.kind is Kind.EVENTUALLY else [next(v for v in comp if not label[v])]
        hops = _cycle(stem[-1], inside, quotient, need, bad)
        keys: Callable[[int], Key] = graph.keys.__getitem__
        return _close(steps, _steps(model, keys, hops, stem[-1]) if hops else [])
    return _lifted_lasso(exp, prop, inside, steps, entry_key)


def _close(steps: list[Step], cycle: list[Step]) -> Trace:
    loop_start = len(steps) - 1
    return Trace(steps + cycle, loop_start=loop_start)


def _lifted_lasso(
    exp: Exploration, prop: Property, comp: set[int], steps: list[Step], entry_key: Key
) -> Trace | None:
    """Generate the real states of ``comp``'s orbits reachable from ``entry_key``; judge there."""
    model, sym, graph = exp.model, exp.symmetry, exp.graph
    assert sym is not None
    ids: dict[Key, int] = {entry_key: 0}
    keys: list[Key] = [entry_key]
    adjacency: dict[int, list[tuple[int, int, Hashable]]] = {}
    todo = [0]
    while todo:
        v = todo.pop()
        out = []
        for ordinal, (action, branches) in enumerate(model.successors(keys[v])):
            cls = model.fairness(keys[v], action)
            for _, k in branches:
                if graph.index.get(sym.canonical(k), -1) not in comp:
                    out.append((-1, ordinal, cls))  # leaves the component: still enabled
                    continue
                if k not in ids:
                    ids[k] = len(keys)
                    keys.append(k)
                    todo.append(ids[k])
                out.append((ids[k], ordinal, cls))
        adjacency[v] = out
    real = _Local(lambda v: adjacency[v])
    mine = next(c for c in strongly_connected(range(len(keys)), real.succ) if 0 in c)
    ok, need = _fair(mine, real)
    if not ok:
        return None
    label = prop.predicate
    bad = (
        []
        if prop.kind is Kind.EVENTUALLY
        else [next(v for v in mine if not label(model.view(keys[v])))]
    )
    hops = _cycle(0, set(mine), real, need, bad)
    return _close(steps, _steps(model, keys.__getitem__, hops, 0) if hops else [])
