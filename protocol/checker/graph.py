"""The explored state graph: interned keys in BFS order, parents, and (optionally) edges.

States are numbered in discovery order, so the list of keys is also the BFS queue and a
parent pointer per state gives shortest paths. Keys and parents live in a store
(`protocol.checker.store`): Python objects (``"object"``) or one flat byte array with an
integer hash index (``"flat"``); ``keys[i]``, ``index[key]`` and ``parent[i]`` read the same
either way. When liveness or probabilities are asked for,
every transition is kept in compact arrays (CSR layout: the edges of state ``i`` are
``edge_start[i] : edge_start[i + 1]``), each with its target, the ordinal of the action it
belongs to within its source state (so branches of one action stay together, as an MDP
needs), the action's weak-fairness class and its probability.
"""

from __future__ import annotations

from array import array
from collections.abc import Hashable, Iterator, Sequence
from fractions import Fraction

from protocol.checker.model import Key
from protocol.checker.store import FlatStore, KeyIndex, KeyList, ObjectStore, make_store

__all__ = ["NONE_CLASS", "EdgeColumns", "StateGraph"]

EdgeColumns = tuple[list[int], list[int], list[int], bytearray]
"""Edges not yet added, column by column: action ordinals, classes, probability numbers and
environmental flags (`StateGraph.add_edges`)."""

NONE_CLASS = -1
"""Fairness class of actions that need never happen (environment, loss, duplication)."""


class StateGraph:
    """Keys, parents and edges of an explored model."""

    def __init__(self, *, edges: bool, store: str = "object") -> None:
        self.store: ObjectStore | FlatStore = make_store(store)
        self.keys: Sequence[Key]
        self.index: dict[Key, int] | KeyIndex
        if isinstance(self.store, ObjectStore):
            self.keys, self.index = self.store.keys, self.store.index
        else:
            self.keys, self.index = KeyList(self.store), KeyIndex(self.store)
        self.parent: array[int] = self.store.parent
        self.initial: list[tuple[Fraction, int]] = []
        self.keep_edges = edges
        self.edge_start = array("q", [0])
        self.edge_dst = array("q")
        self.edge_action = array("l")
        self.edge_class = array("l")
        self.edge_prob = array("l")
        self.edge_env = bytearray()
        self.classes: dict[Hashable, int] = {}
        self.class_values: list[Hashable] = []
        self.probs: dict[Fraction, int] = {}
        self.prob_values: list[Fraction] = []

    def __len__(self) -> int:
        return len(self.store)

    def add(self, key: Key, parent: int) -> tuple[int, bool]:
        """The index of ``key``, adding it (with ``parent``) when new; and whether it was new."""
        return self.store.add(key, parent)

    def class_id(self, cls: Hashable | None) -> int:
        if cls is None:
            return NONE_CLASS
        found = self.classes.get(cls)
        if found is None:
            found = self.classes[cls] = len(self.class_values)
            self.class_values.append(cls)
        return found

    def add_edge(self, dst: int, action: int, cls: int, prob: Fraction, env: bool) -> None:
        pid = self.prob_id(prob)
        self.edge_dst.append(dst)
        self.edge_action.append(action)
        self.edge_class.append(cls)
        self.edge_prob.append(pid)
        self.edge_env.append(env)

    def prob_id(self, prob: Fraction) -> int:
        """The number of a transition probability (numbered as first met)."""
        pid = self.probs.get(prob)
        if pid is None:
            pid = self.probs[prob] = len(self.prob_values)
            self.prob_values.append(prob)
        return pid

    def forget_numbers(self, classes: int, probs: int) -> None:
        """Forget the fairness classes and probabilities numbered from ``classes`` and
        ``probs`` on (numbered for states a bounded run then did not expand)."""
        for cls in self.class_values[classes:]:
            del self.classes[cls]
        del self.class_values[classes:]
        for prob in self.prob_values[probs:]:
            del self.probs[prob]
        del self.prob_values[probs:]

    def add_edges(self, targets: Sequence[int], edges: EdgeColumns, ends: Sequence[int]) -> None:
        """The edges of several states in a row, each state closed: edge ``c`` goes to
        ``targets[c]``, with action ordinal, class, probability number (`prob_id`) and
        environmental flag ``edges[k][c]``; the states' edges end at ``ends`` (counted from
        the first edge given). The same arrays as `add_edge` edge by edge and `close_state`
        after each state."""
        count = ends[-1] if ends else 0
        base = len(self.edge_dst)
        actions, classes, pids, envs = edges
        self.edge_dst.extend(targets[:count])
        self.edge_action.extend(actions[:count])
        self.edge_class.extend(classes[:count])
        self.edge_prob.extend(pids[:count])
        self.edge_env.extend(envs[:count])
        self.edge_start.extend([base + end for end in ends])

    def close_state(self) -> None:
        """Mark the end of the current state's edges (call once per expanded state, in order)."""
        self.edge_start.append(len(self.edge_dst))

    @property
    def expanded(self) -> int:
        """How many states have their edges recorded."""
        return len(self.edge_start) - 1

    def edges(self, i: int) -> range:
        return range(self.edge_start[i], self.edge_start[i + 1])

    def successors(self, i: int) -> Iterator[int]:
        for e in self.edges(i):
            yield self.edge_dst[e]

    def path_to(self, i: int) -> list[int]:
        """State indices of the shortest path from an initial state to ``i``."""
        path = [i]
        while self.parent[path[-1]] >= 0:
            path.append(self.parent[path[-1]])
        return path[::-1]

    def stored_bytes(self) -> int:
        """Bytes held per the structures above (the store's keys, index, parents; edges)."""
        import sys

        total = self.store.stored_bytes()
        for arr in (
            self.edge_start,
            self.edge_dst,
            self.edge_action,
            self.edge_class,
            self.edge_prob,
        ):
            total += sys.getsizeof(arr)
        return total + sys.getsizeof(self.edge_env)
