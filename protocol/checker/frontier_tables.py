"""Look-up tables for the numpy frontier (`protocol.checker.frontier`), filled from a
`protocol.system.System`'s own memoised steps.

Each table maps interned ids (a module's local state, a message, a channel's contents) to
what the system's Python code computed for them, as numpy arrays, so a whole frontier is
looked up at once. A table starts empty; a look-up that misses asks the system (its
`protocol.interning.LocalSteps`: ``step``, ``pop``, ``push``, which memoise too) once for
each distinct missing entry, stores the answer and looks up again. Nothing here computes a
protocol step: the automaton runs only inside the system's code.

- `LazyTable`: a dense 1-D or 2-D ``int64`` array (``MISS`` where unknown) that grows by
  doubling to the largest index asked for.
- `distinct_rows`: the distinct rows of an array of ids, by one sort.
- `Orbits`: a `protocol.checker.symmetry.Symmetry` as column permutations of rows.
- `Outcomes`: the outcomes of the memoised steps met so far, one *group* per step: how many
  outcomes, and for each its next local state and its sends (port and message), padded
  with ``-1``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from protocol.interning import StepOut

__all__ = ["MISS", "Ints", "LazyTable", "Orbits", "Outcomes", "TableLimitError", "distinct_rows"]

Ints = npt.NDArray[np.int64]

MISS = -2
"""An entry not asked for yet (-1 means something: an overflowing push)."""

_MAX_CELLS = 1 << 27
"""The most cells a table holds (1 GiB of int64): a model that needs more is refused."""


class TableLimitError(MemoryError):
    """A look-up table would outgrow `_MAX_CELLS`."""


def _grown(size: int, needed: int) -> int:
    while size < needed:
        size *= 2
    return size


class LazyTable:
    """A dense table of ``int64`` over one or two id axes, filled on demand by ``fill``.

    ``fill(x)`` (one axis) or ``fill(x, y)`` (two) is called once for each distinct index
    asked for and not yet known; it returns the entry (never `MISS`).
    """

    def __init__(self, fill: Callable[..., int], axes: int) -> None:
        self._fill = fill
        self._axes = axes
        self.cells: Ints = np.full((16,) * axes, MISS, dtype=np.int64)

    def _fit(self, highs: Sequence[int]) -> None:
        shape = self.cells.shape
        if all(h < s for h, s in zip(highs, shape, strict=True)):
            return
        new = tuple(_grown(s, h + 1) for h, s in zip(highs, shape, strict=True))
        if int(np.prod(new)) > _MAX_CELLS:
            raise TableLimitError(f"a frontier look-up table would need {new} cells")
        grown = np.full(new, MISS, dtype=np.int64)
        grown[tuple(slice(0, s) for s in shape)] = self.cells
        self.cells = grown

    def get(self, x: Ints, y: Ints | None = None) -> Ints:
        """The entries at ``x`` (and ``y``), asking ``fill`` for the missing ones."""
        if x.size == 0:
            return np.zeros(0, dtype=np.int64)
        if y is None:
            self._fit([int(x.max())])
            out: Ints = self.cells[x]
            missed = out == MISS
            if missed.any():
                for a in np.unique(x[missed]).tolist():
                    self.cells[a] = self._fill(a)
                out = self.cells[x]
            return out
        self._fit([int(x.max()), int(y.max())])
        out = self.cells[x, y]
        missed = out == MISS
        if missed.any():
            xs, ys = x[missed], y[missed]
            pairs = np.unique(xs * np.int64(self.cells.shape[1]) + ys)
            width = self.cells.shape[1]
            for code in pairs.tolist():
                a, b = divmod(code, width)
                self.cells[a, b] = self._fill(a, b)
            out = self.cells[x, y]
        return out


class Outcomes:
    """The outcomes of memoised steps, by group: ``count[g]`` outcomes, outcome ``k`` going
    to local state ``state[g, k]`` with sends ``port[g, k, j]``, ``message[g, k, j]``
    (``-1`` past its last send, ``sends[g, k]`` of them)."""

    def __init__(self) -> None:
        self.groups = 0
        self.count: Ints = np.zeros(16, dtype=np.int64)
        self.state: Ints = np.full((16, 1), -1, dtype=np.int64)
        self.sends: Ints = np.zeros((16, 1), dtype=np.int64)
        self.port: Ints = np.full((16, 1, 1), -1, dtype=np.int64)
        self.message: Ints = np.full((16, 1, 1), -1, dtype=np.int64)

    @property
    def most(self) -> int:
        """The most outcomes of any group (the width of `state`)."""
        return int(self.state.shape[1])

    def add(self, outs: tuple[StepOut, ...]) -> int:
        """A new group for a step's outcomes; its number."""
        g = self.groups
        k = max(1, len(outs))
        j = max([1, *(len(o.sends) for o in outs)])
        rows = _grown(self.count.shape[0], g + 1)
        if rows != self.count.shape[0] or k > self.most or j > self.port.shape[2]:
            self._resize(rows, max(k, self.most), max(j, self.port.shape[2]))
        self.count[g] = len(outs)
        for n, o in enumerate(outs):
            self.state[g, n] = o.state
            self.sends[g, n] = len(o.sends)
            for s, (port, mid) in enumerate(o.sends):
                self.port[g, n, s] = port
                self.message[g, n, s] = mid
        self.groups = g + 1
        return g

    def _resize(self, rows: int, k: int, j: int) -> None:
        def grow(old: Ints, shape: tuple[int, ...], fill: int) -> Ints:
            new = np.full(shape, fill, dtype=np.int64)
            new[tuple(slice(0, s) for s in old.shape)] = old
            return new

        self.count = grow(self.count, (rows,), 0)
        self.state = grow(self.state, (rows, k), -1)
        self.sends = grow(self.sends, (rows, k), 0)
        self.port = grow(self.port, (rows, k, j), -1)
        self.message = grow(self.message, (rows, k, j), -1)


_MIX = np.uint64(0x9E3779B97F4A7C15)


def _words(rows: npt.NDArray[Any]) -> list[npt.NDArray[np.uint64]]:
    """The rows packed exactly into as few 64-bit words as the columns' largest values need
    (none when every row is the same)."""
    count = rows.shape[0]
    words: list[npt.NDArray[np.uint64]] = []
    used = 64
    for col, top in enumerate(rows.max(axis=0).tolist() if rows.shape[1] else []):
        bits = int(top).bit_length()
        if not bits:
            continue
        if used + bits > 64:
            words.append(np.zeros(count, dtype=np.uint64))
            used = 0
        words[-1] |= rows[:, col].astype(np.uint64) << np.uint64(used)
        used += bits
    return words


def _first_of_each(key: npt.NDArray[np.uint64], groups: bool) -> tuple[Ints, Ints]:
    """The first index of each distinct value of ``key`` (ascending) and (``groups``) each
    element's group, numbered by first occurrence: one unstable sort, the smallest index of
    each run of equal values (several times faster than a stable sort)."""
    order = np.argsort(key)
    ranked = key[order]
    starts = np.flatnonzero(np.concatenate(([True], ranked[1:] != ranked[:-1])))
    first = np.minimum.reduceat(order, starts)
    if not groups:
        return np.sort(first).astype(np.int64), np.zeros(0, dtype=np.int64)
    by_first = np.argsort(first)
    number = np.empty_like(by_first)
    number[by_first] = np.arange(by_first.size)
    run = np.zeros(key.size, dtype=np.int64)
    run[starts[1:]] = 1
    inverse = np.empty(key.size, dtype=np.int64)
    inverse[order] = number[np.cumsum(run)]
    return first[by_first].astype(np.int64), inverse


def distinct_rows(rows: npt.NDArray[Any], *, groups: bool = True) -> tuple[Ints, Ints]:
    """The first occurrence of each distinct row of ``rows`` (a 2-D array of non-negative
    integers), ascending, and (``groups``) for every row the number of its group, its
    position in that list (else an empty array).

    Rows are packed exactly into 64-bit words (`_words`); one word is sorted as is, several
    are mixed into one hash, and every row is checked against its group's first row (a
    collision falls back to numpy's exact `numpy.unique` over the words)."""
    count = rows.shape[0]
    none = np.zeros(0, dtype=np.int64)
    if not count:
        return none, none
    words = _words(rows)
    if not words:  # every row the same
        return np.zeros(1, dtype=np.int64), np.zeros(count if groups else 0, dtype=np.int64)
    if len(words) == 1:
        return _first_of_each(words[0], groups)
    mixed = words[0] * _MIX
    for word in words[1:]:
        mixed = (mixed ^ (mixed >> np.uint64(29))) * _MIX + word
    first, inverse = _first_of_each(mixed, True)
    rep = first[inverse]
    if all(bool(np.array_equal(word[rep], word)) for word in words):
        return first, (inverse if groups else none)
    _, first, inverse = np.unique(
        np.stack(words, axis=1), axis=0, return_index=True, return_inverse=True
    )
    order = np.argsort(first, kind="stable")  # groups numbered by first occurrence
    number = np.empty_like(order)
    number[order] = np.arange(order.size)
    return first[order].astype(np.int64), (number[inverse.reshape(-1)] if groups else none)


class Orbits:
    """The canonical rows of a `protocol.checker.symmetry.Symmetry` (static links: every
    automorphism is a permutation of the module and channel slots and fixes the rest), for
    many rows at once: the smallest permuted vector, compared as tuples of ints as
    `Symmetry.canonical` compares them."""

    def __init__(self, system: Any, symmetry: Any) -> None:
        if not system.wiring.static:
            raise ValueError("rows are permuted by columns only when links never change")
        self.moving = system.n + system.channels  # the slots a permutation moves
        probe = list(range(system.layout.slots))
        self.sources = np.array(
            [symmetry.apply_vec(probe, g)[: self.moving] for g in range(symmetry.order)],
            dtype=np.int64,
        )
        self.modules = system.n

    def canonical(self, rows: npt.NDArray[Any]) -> npt.NDArray[Any]:
        """``rows`` (slots, then any further columns, kept) with their moving slots replaced
        by those of the smallest permuted vector of each."""
        if self.sources.shape[0] == 1 or not rows.shape[0]:
            return rows
        n, moving = self.modules, self.moving
        bits = [
            max(1, int(rows[:, :n].max()).bit_length()),
            max(1, int(rows[:, n:moving].max()).bit_length()) if moving > n else 1,
        ]
        widths = [bits[0]] * n + [bits[1]] * (moving - n)
        best = self._packed(rows, self.sources[0], widths)
        choice = np.zeros(rows.shape[0], dtype=np.int64)
        for g in range(1, self.sources.shape[0]):
            words = self._packed(rows, self.sources[g], widths)
            less = np.zeros(rows.shape[0], dtype=bool)
            equal = np.ones(rows.shape[0], dtype=bool)
            for mine, theirs in zip(words, best, strict=True):
                less |= equal & (mine < theirs)
                equal &= mine == theirs
            choice[less] = g
            best = [np.where(less, a, b) for a, b in zip(words, best, strict=True)]
        out = rows.copy()
        out[:, :moving] = rows[np.arange(rows.shape[0])[:, None], self.sources[choice]]
        return out

    @staticmethod
    def _packed(
        rows: npt.NDArray[Any], source: Ints, widths: list[int]
    ) -> list[npt.NDArray[np.uint64]]:
        """The permuted rows' slots packed into 64-bit words, the first slot highest, so that
        comparing the words in order compares the vectors lexicographically."""
        words: list[npt.NDArray[np.uint64]] = []
        used = 64
        for position, column in enumerate(source.tolist()):
            width = widths[position]
            if used + width > 64:
                words.append(np.zeros(rows.shape[0], dtype=np.uint64))
                used = 0
            words[-1] = (words[-1] << np.uint64(width)) | rows[:, column].astype(np.uint64)
            used += width
        return words
