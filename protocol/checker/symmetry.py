"""Symmetry reduction under the topology's automorphism group, computed, never assumed.

An automorphism is a relabelling of modules that maps every potential link onto a potential
link with the same port labels and the same role (present at start, attachable, detachable),
and the set of modules that may crash onto itself. Modules are anonymous and their automaton
sees only ports, so such a relabelling maps runs to runs. A 6-module rolling loop has the 6
rotations (a reflection would swap FRONT and BACK, which ports do not allow); a mis-oriented
cycle may have reflections; a chain usually has none.

The checker stores one canonical representative per orbit (the smallest permuted state
vector). That is sound for safety when every property is symmetric, which the checker tests
on the states it visits; liveness lifts each candidate component back to real states (see
`protocol.checker.liveness`), so fairness is never judged on the quotient alone.

Examples
--------
>>> from protocol.automaton import Automaton, stay
>>> from protocol.system import System
>>> from protocol.topology import Topology
>>> class Idle(Automaton[int]):
...     def initial(self): return 0
...     def step(self, state, event): return stay(state)
>>> ring = System(Topology.parse("0.B-1.F 1.B-2.F 2.B-3.F 3.B-0.F"), Idle())
>>> Symmetry(ring).order
4
"""

from __future__ import annotations

import operator
from collections.abc import Hashable, Sequence
from typing import TYPE_CHECKING, Any

import networkx as nx
from networkx.algorithms.isomorphism import GraphMatcher, categorical_node_match

from protocol.checker.model import Key
from protocol.topology import End, Link

if TYPE_CHECKING:
    from protocol.system import System

__all__ = ["Symmetry", "SymmetryError", "automorphisms_of"]


class SymmetryError(ValueError):
    """A permutation that is not an automorphism, or a property that breaks the symmetry."""


def _encoding(system: System) -> nx.Graph[Any]:
    env = system.environment
    g: nx.Graph[Any] = nx.Graph()
    for m in range(system.n):
        g.add_node(("m", m), label=("module", m in env.crash, system.module_label(m)))
    for i, lk in enumerate(system.links):
        role = (lk in system.topology.links, lk in env.attach, lk in env.detach)
        g.add_node(("l", i), label=("link", *role))
        for end in lk.ends:
            g.add_node(("p", end), label=("port", int(end.port)))
            g.add_edge(("m", end.module), ("p", end))
            g.add_edge(("p", end), ("l", i))
    return g


def automorphisms_of(system: System) -> list[tuple[int, ...]]:
    """Every module permutation that is an automorphism of the system's potential links."""
    g = _encoding(system)
    found = set()
    for mapping in GraphMatcher(
        g, g, node_match=categorical_node_match("label", None)
    ).isomorphisms_iter():
        found.add(tuple(mapping[("m", m)][1] for m in range(system.n)))
    return sorted(found)


class Symmetry:
    """Canonical forms of a `System`'s states under a group of module permutations.

    Parameters
    ----------
    system
        The model.
    group
        Module permutations (``perm[m]`` is the image of module ``m``); by default the full
        automorphism group, computed. Each given permutation is checked to be an automorphism.
    """

    def __init__(self, system: System, group: Sequence[Sequence[int]] | None = None) -> None:
        self.system = system
        autos = set(automorphisms_of(system))
        perms = sorted(autos) if group is None else [tuple(p) for p in group]
        identity = tuple(range(system.n))
        for perm in perms:
            if perm not in autos:
                raise SymmetryError(
                    f"{list(perm)} is not an automorphism of {system.topology}: "
                    f"{_why(system, perm)}"
                )
        if identity not in perms:
            perms.insert(0, identity)
        self.perms: list[tuple[int, ...]] = perms
        self._slots = [self._slot_map(p) for p in perms]
        self._links = [self._link_map(p) for p in perms]
        self._keep_initial_invariant(explicit=group is not None)
        self._getters = (
            [operator.itemgetter(*src) for src in self._slots] if system.wiring.static else None
        )

    def _keep_initial_invariant(self, *, explicit: bool) -> None:
        """Drop (or, for a given group, refuse) permutations that move the initial states."""
        starts = {k for _, k in self.system.initial()}
        keep = [
            g for g in range(len(self.perms)) if all(self.apply(k, g) in starts for k in starts)
        ]
        if explicit and len(keep) != len(self.perms):
            bad = next(self.perms[g] for g in range(len(self.perms)) if g not in keep)
            raise SymmetryError(f"{list(bad)} does not map the initial states onto themselves")
        self.perms = [self.perms[g] for g in keep]
        self._slots = [self._slots[g] for g in keep]
        self._links = [self._links[g] for g in keep]

    @property
    def order(self) -> int:
        return len(self.perms)

    def _link_map(self, perm: Sequence[int]) -> list[tuple[int, bool]]:
        """For each potential link: its image index, and whether its ends swap places."""
        s, out = self.system, []
        for lk in s.links:
            a, b = End(perm[lk.a.module], lk.a.port), End(perm[lk.b.module], lk.b.port)
            image = Link(a, b)
            out.append((s.links.index(image), image.a != a))
        return out

    def _slot_map(self, perm: Sequence[int]) -> list[int]:
        """``src`` such that the permuted vector is ``[vec[src[i]] for i in slots]``."""
        s = self.system
        src = list(range(s.slots))
        for m in range(s.n):
            src[perm[m]] = m
        for lk_index, (image, swapped) in enumerate(self._link_map(perm)):
            for direction in (0, 1):
                src[s.n + 2 * image + (direction ^ swapped)] = s.n + 2 * lk_index + direction
        return src

    def apply_vec(self, vec: Sequence[int], g: int) -> list[int]:
        """The state vector with modules relabelled by permutation ``g``."""
        src = self._slots[g]
        out = [vec[i] for i in src]
        s = self.system
        if len(self._links[g]) > 0:
            mask = s.layout.mask(vec)
            image = 0
            for lk_index, (target, _) in enumerate(self._links[g]):
                if mask >> lk_index & 1:
                    image |= 1 << target
            s.layout.set_mask(out, image)
        return out

    def apply(self, key: Key, g: int) -> Key:
        return self.system.encode(self.apply_vec(self.system.decode(key), g))

    def canonical(self, key: Key) -> Key:
        """The orbit representative: the smallest permuted vector."""
        if not isinstance(key, bytes):
            return key  # OVERFLOW and other sentinels
        vec = self.system.decode(key)
        if self._getters is not None:
            # Links never change: the mask is fixed by every automorphism, so a permutation
            # is a pure reordering of slots, done in C by itemgetter.
            best = min(get(vec) for get in self._getters)
            return self.system.encode(best)
        candidates = (self.apply_vec(vec, g) for g in range(1, self.order))
        return self.system.encode(min(min(candidates, default=vec), vec))

    def orbit(self, key: Key) -> list[Key]:
        """Every distinct image of ``key``."""
        return list(dict.fromkeys(self.apply(key, g) for g in range(self.order)))

    def apply_class(self, cls: Hashable, g: int) -> Hashable:
        """A fairness class under permutation ``g`` (channels and modules move)."""
        if not isinstance(cls, tuple) or len(cls) < 2:
            return cls
        kind, arg, *rest = cls
        if kind == "deliver":
            s = self.system
            return (kind, self._slots_inverse_channel(arg, g) - s.n, *rest)
        if kind in ("tick", "start") and isinstance(arg, int) and arg >= 0:
            return (kind, self.perms[g][arg], *rest)
        return cls

    def _slots_inverse_channel(self, ch: int, g: int) -> int:
        return self._slots[g].index(self.system.n + ch)


def _why(system: System, perm: Sequence[int]) -> str:
    if sorted(perm) != list(range(system.n)):
        return "not a permutation of the modules"
    for lk in system.links:
        image = Link(End(perm[lk.a.module], lk.a.port), End(perm[lk.b.module], lk.b.port))
        if image not in system.links:
            return f"link {lk} maps to {image}, which is not a link"
        if (lk in system.topology.links) != (image in system.topology.links):
            return f"link {lk} maps to {image}, which differs in being present at start"
    return "it does not preserve the attachable, detachable or crash sets"
