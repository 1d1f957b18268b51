"""Non-isomorphic connected port graphs: a streaming generator and an independent counter.

Two configurations are the same when a relabelling of modules maps one onto the other; ports
keep their labels. A configuration is an underlying simple graph ``G`` plus a *port assignment*:
for every module, an injective choice of port for each of its incident links. Two
configurations are isomorphic exactly when their underlying graphs are, and (on one fixed
labelled copy of ``G``) their assignments lie in one orbit of ``Aut(G)``.

The generator walks the underlying graphs (one labelled copy per isomorphism class) and, for
each, yields the assignments that are lexicographically smallest in their ``Aut(G)`` orbit:
one canonical representative per class, with memory bounded by ``|Aut(G)|``, never by the
number of configurations listed.

The counter uses Burnside's lemma instead: the number of orbits is the mean number of
assignments fixed by an automorphism, and an automorphism ``s`` fixes an assignment only if,
for each cycle ``C`` of ``s`` on modules with representative ``v``, ``s^|C|`` fixes every
link at ``v``; then the labels at ``v`` are free (``k!/(k - deg v)!`` choices) and determine
the whole cycle.

Examples
--------
>>> count_configurations(2)
21
>>> [count_configurations(n, "F,B") for n in range(1, 7)]
[1, 3, 6, 14, 20, 45]
>>> len(list(configurations(2)))
21
"""

from __future__ import annotations

import itertools
import math
import warnings
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from functools import lru_cache

import networkx as nx
from networkx.algorithms.isomorphism import GraphMatcher

from protocol.groundtruth import rolling_loops
from protocol.guard import checkpoint
from protocol.topology import ALL_PORTS, End, Link, Port, Topology, TopologyError, parse_ports

__all__ = [
    "ATLAS_MAX_NODES",
    "automorphisms",
    "configurations",
    "connected_graphs",
    "count_configurations",
]

ATLAS_MAX_NODES = 7
"""networkx's graph atlas lists every graph up to this many nodes; larger n are grown."""

Predicate = Callable[[Topology], bool]


def _check(n: int, ports: str | Iterable[str | Port]) -> tuple[Port, ...]:
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise TopologyError(f"the number of modules must be at least 1, got {n!r}")
    return parse_ports(ports)


# -- underlying graphs ------------------------------------------------------------------------
def connected_graphs(n: int, max_degree: int) -> tuple[nx.Graph[int], ...]:
    """One labelled copy (nodes ``0..n-1``) of every connected simple graph, degrees bounded.

    >>> [len(connected_graphs(n, 6)) for n in range(1, 6)]
    [1, 1, 2, 6, 21]
    """
    if n < 1:
        raise TopologyError(f"the number of modules must be at least 1, got {n}")
    return _connected_graphs(n, max(0, max_degree))


def _connected_graphs(n: int, max_degree: int) -> tuple[nx.Graph[int], ...]:
    return tuple(_graph_stream(n, max_degree))


_LEVELS: dict[tuple[int, int], tuple[nx.Graph[int], ...]] = {}
"""Complete levels grown so far (n > `ATLAS_MAX_NODES`), by (n, max_degree)."""


def _graph_stream(n: int, max_degree: int) -> Iterator[nx.Graph[int]]:
    """The graphs of `connected_graphs`, yielded as they are found (the first at once)."""
    if n == 1:
        yield nx.empty_graph(1)
        return
    if max_degree == 0:
        return
    if max_degree <= 2:
        if n == 2 or max_degree == 2:
            yield nx.path_graph(n)
        if max_degree == 2 and n >= 3:
            yield nx.cycle_graph(n)
        return
    if n <= ATLAS_MAX_NODES:
        yield from _atlas(n, max_degree)
        return
    # Grown level by level from the largest level known: a loop, not recursion (the chain of
    # generators is as long as the callers' size caps allow).
    known = max((m for m, k in _LEVELS if k == max_degree and m <= n), default=ATLAS_MAX_NODES)
    stream: Iterator[nx.Graph[int]] = iter(
        _LEVELS[(known, max_degree)] if known > ATLAS_MAX_NODES else _atlas(known, max_degree)
    )
    for m in range(known + 1, n + 1):
        stream = _extend(stream, m, max_degree)
    yield from stream


@lru_cache(maxsize=64)
def _atlas(n: int, max_degree: int) -> tuple[nx.Graph[int], ...]:
    return tuple(
        g
        for g in nx.graph_atlas_g()
        if g.number_of_nodes() == n
        and nx.is_connected(g)
        and max(d for _, d in g.degree()) <= max_degree
    )


def _grow(n: int, max_degree: int) -> tuple[nx.Graph[int], ...]:
    """The connected graphs on n nodes grown from those on n - 1 (uncached: for tests that
    compare growing with the atlas)."""
    return tuple(_extend(iter(_connected_graphs(n - 1, max_degree)), n, max_degree, keep=False))


def _extend(
    bases: Iterator[nx.Graph[int]], n: int, max_degree: int, *, keep: bool = True
) -> Iterator[nx.Graph[int]]:
    """Connected graphs on n nodes from those on n - 1 by adding a node (every connected graph
    has a vertex whose removal leaves it connected), deduplicated by isomorphism; the level is
    kept once complete (``keep``)."""
    buckets: dict[str, list[nx.Graph[int]]] = {}
    found: list[nx.Graph[int]] = []
    for count, base in enumerate(bases):
        checkpoint(count, unit=f"graphs of {n - 1}")
        free = [v for v in base if base.degree(v) < max_degree]
        for size in range(1, min(max_degree, len(free)) + 1):
            for nbrs in itertools.combinations(free, size):
                g = base.copy()
                g.add_edges_from((n - 1, v) for v in nbrs)
                with warnings.catch_warnings():  # networkx 3.5 notes its hashes changed
                    warnings.simplefilter("ignore", UserWarning)
                    key = nx.weisfeiler_lehman_graph_hash(g, iterations=3)
                bucket = buckets.setdefault(key, [])
                if not any(nx.is_isomorphic(g, h) for h in bucket):
                    bucket.append(g)
                    found.append(g)
                    yield g
    if keep:
        _LEVELS[(n, max_degree)] = tuple(found)


def automorphisms(graph: nx.Graph[int]) -> tuple[tuple[int, ...], ...]:
    """Every automorphism of ``graph`` (nodes ``0..n-1``) as a tuple ``perm[v] = image of v``.

    >>> len(automorphisms(nx.cycle_graph(6)))
    12
    """
    n = graph.number_of_nodes()
    found = {tuple(m[v] for v in range(n)) for m in GraphMatcher(graph, graph).isomorphisms_iter()}
    return tuple(sorted(found))


# -- the generator ----------------------------------------------------------------------------
@dataclass(frozen=True)
class _Layout:
    """A labelled graph's flags (module, link) in a fixed order, and how automorphisms move them."""

    edges: tuple[tuple[int, int], ...]
    flags: tuple[tuple[int, int], ...]  # (module, edge index), grouped by module
    degrees: tuple[int, ...]
    sources: tuple[tuple[int, ...], ...]  # per non-identity automorphism: src[g] = preimage flag

    @classmethod
    def of(cls, graph: nx.Graph[int]) -> _Layout:
        n = graph.number_of_nodes()
        edges = tuple(sorted((min(u, w), max(u, w)) for u, w in graph.edges()))
        index = {e: i for i, e in enumerate(edges)}
        flags = tuple((v, i) for v in range(n) for i, e in enumerate(edges) if v in e)
        where = {f: i for i, f in enumerate(flags)}
        sources = []
        for perm in automorphisms(graph):
            if perm == tuple(range(n)):
                continue
            image = [0] * len(flags)
            for f, (v, e) in enumerate(flags):
                u, w = edges[e]
                moved = index[(min(perm[u], perm[w]), max(perm[u], perm[w]))]
                image[f] = where[(perm[v], moved)]
            src = [0] * len(flags)
            for f, g in enumerate(image):
                src[g] = f
            sources.append(tuple(src))
        degrees = tuple(int(graph.degree(v)) for v in range(n))
        return cls(edges, flags, degrees, tuple(sources))

    def is_orbit_minimum(self, labels: tuple[int, ...]) -> bool:
        for src in self.sources:
            for g, f in enumerate(src):
                moved, here = labels[f], labels[g]
                if moved != here:
                    if moved < here:
                        return False
                    break
        return True

    def topology(self, n: int, labels: tuple[int, ...]) -> Topology:
        ends: dict[int, list[End]] = {}
        for (v, e), port in zip(self.flags, labels, strict=True):
            ends.setdefault(e, []).append(End(v, Port(port)))
        return Topology(n, (Link(*ends[e]) for e in range(len(self.edges))))

    def assignments(self, ports: tuple[Port, ...]) -> Iterator[tuple[int, ...]]:
        """Every valid assignment, in lexicographic order of the flat label tuple."""
        per_module = [
            list(itertools.permutations([int(p) for p in ports], d)) for d in self.degrees
        ]
        for choice in itertools.product(*per_module):
            yield tuple(itertools.chain.from_iterable(choice))


def configurations(
    n: int,
    ports: str | Iterable[str | Port] = ALL_PORTS,
    *,
    trees: bool = False,
    loops_only: bool = False,
) -> Iterator[Topology]:
    """Yield one canonical representative of each class of connected simple port graphs.

    Parameters
    ----------
    n
        Number of modules, at least 1.
    ports
        The port subset links may use (default all six), e.g. ``"F,B"``.
    trees
        Only configurations whose underlying graph is a tree.
    loops_only
        Only configurations containing a rolling-track loop (BACK -> FRONT all round).

    Examples
    --------
    >>> [str(t) for t in configurations(3, "F,B", loops_only=True)]
    ['0.F-1.B 0.B-2.F 1.F-2.B']
    >>> list(configurations(6, trees=True, loops_only=True))
    []
    """
    subset = _check(n, ports)
    if trees and loops_only:  # a tree has no cycle, so no loop
        return
    examined = 0
    for graph in _graph_stream(n, len(subset)):
        if trees and graph.number_of_edges() != n - 1:
            continue
        layout = _Layout.of(graph)
        for labels in layout.assignments(subset):
            examined += 1
            if examined % 1024 == 0:  # filters may pass over many before the next yield
                checkpoint(examined, unit="assignments examined")
            if not layout.is_orbit_minimum(labels):
                continue
            topology = layout.topology(n, labels)
            if loops_only and not rolling_loops(topology):
                continue
            yield topology


# -- the counter ------------------------------------------------------------------------------
def count_configurations(
    n: int,
    ports: str | Iterable[str | Port] = ALL_PORTS,
    *,
    trees: bool = False,
    loops_only: bool = False,
) -> int:
    """The number of classes `configurations` yields, by Burnside's lemma (no listing).

    With ``loops_only`` the fixed assignments of each automorphism are built and tested, which
    is still independent of the generator but costs about as much as listing.
    """
    subset = _check(n, ports)
    k = len(subset)
    if trees and loops_only:
        return 0  # a loop is a cycle of links, and a tree has none
    total = 0
    for count, graph in enumerate(_graph_stream(n, k)):
        checkpoint(count, unit="graphs")
        if trees and graph.number_of_edges() != n - 1:
            continue
        perms = automorphisms(graph)
        if loops_only:
            fixed = sum(_count_fixed_with(graph, p, subset, _has_loop) for p in perms)
        else:
            fixed = sum(_fixed_count(graph, p, k) for p in perms)
        orbits, rest = divmod(fixed, len(perms))
        assert rest == 0, "Burnside's sum must divide by the group order"
        total += orbits
    return total


def _cycles(perm: tuple[int, ...]) -> list[list[int]]:
    seen: set[int] = set()
    cycles = []
    for v in range(len(perm)):
        if v not in seen:
            cycle = [v]
            seen.add(v)
            while perm[cycle[-1]] != v:
                cycle.append(perm[cycle[-1]])
                seen.add(cycle[-1])
            cycles.append(cycle)
    return cycles


def _power(perm: tuple[int, ...], v: int, times: int) -> int:
    for _ in range(times):
        v = perm[v]
    return v


def _fixed_count(graph: nx.Graph[int], perm: tuple[int, ...], k: int) -> int:
    count = 1
    for cycle in _cycles(perm):
        v, length = cycle[0], len(cycle)
        if any(_power(perm, w, length) != w for w in graph[v]):
            return 0
        count *= math.perm(k, graph.degree(v))
    return count


def _has_loop(topology: Topology) -> bool:
    return bool(rolling_loops(topology))


def _count_fixed_with(
    graph: nx.Graph[int], perm: tuple[int, ...], ports: tuple[Port, ...], keep: Predicate
) -> int:
    """Assignments fixed by ``perm`` that satisfy ``keep``, built cycle by cycle."""
    n = graph.number_of_nodes()
    cycles = _cycles(perm)
    choices = []
    for cycle in cycles:
        v, length = cycle[0], len(cycle)
        if any(_power(perm, w, length) != w for w in graph[v]):
            return 0
        nbrs = sorted(graph[v])
        choices.append([(cycle, nbrs, lab) for lab in itertools.permutations(ports, len(nbrs))])
    count = 0
    for tried, pick in enumerate(itertools.product(*choices)):
        if not tried % 4096:
            checkpoint(tried, unit="port assignments")  # one graph can have millions
        ends: dict[frozenset[int], list[End]] = {}
        for cycle, nbrs, labels in pick:
            for j, u in enumerate(cycle):
                for w, port in zip(nbrs, labels, strict=True):
                    wj = _power(perm, w, j)
                    ends.setdefault(frozenset((u, wj)), []).append(End(u, port))
        if keep(Topology(n, (Link(*pair) for pair in ends.values()))):
            count += 1
    return count
