"""A worker's level expanded by the numpy core (`protocol.checker.frontier`), where it applies.

`protocol.checker.partition.Worker` expands its frontier state by state with ``next_keys``;
for a model the numpy core takes (`protocol.checker.frontier.refusal` says none), `Rows`
expands it a run at a time instead: the run's state vectors read from the worker's store, the
next rows made by the core's own successor function (its tables filled from the system's
interned steps, which the worker shares with the others), made canonical under symmetry,
deduplicated, and handed back as key bytes with their parents (global ids). The same next
states as ``next_keys`` gives, so the same states, transitions and verdicts.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from protocol.checker.frontier import CHUNK, Frontier, refusal
from protocol.checker.frontier_tables import distinct_rows
from protocol.checker.model import OVERFLOW, Model
from protocol.checker.properties import Property
from protocol.checker.store import FlatStore
from protocol.checker.symmetry import Symmetry

__all__ = ["Level", "Rows", "numpy_core"]


@dataclass
class Level:
    """What expanding a frontier gave: distinct next keys end to end, their parents."""

    blob: bytes = b""
    parents: npt.NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, np.int64))
    transitions: int = 0
    overflow: int = -1
    """A parent (global id) of the overflow, -1 when no step overflowed."""
    stuck: list[int] = field(default_factory=list)
    """Local ids of the states with no next state."""
    aborted: bool = False


def numpy_core(model: Model, symmetry: Symmetry | None, core: str) -> bool:
    """Whether workers expand with the numpy core: ``core`` auto where it applies, numpy
    (refused where it does not: `ValueError` with the core's reason), python never."""
    if core == "python":
        return False
    why = refusal(
        model, store="flat", symmetry=symmetry is not None, reduction=False, edges=False, fast=True
    )
    if why is not None and core == "numpy":
        raise ValueError(why)
    return why is None


class Rows:
    """The numpy core's successors of a worker's states."""

    def __init__(self, system: Any, store: FlatStore, symmetry: Symmetry | None) -> None:
        def unused(*_: Any) -> None:
            raise AssertionError("a worker labels its states itself")

        self.store = store
        self.core = Frontier(system, store, unused, unused, [], symmetry=symmetry)

    def values(self, prop: Property, start: int, stop: int) -> npt.NDArray[np.bool_]:
        """Whether ``prop``'s predicate holds on each of states ``start .. stop - 1`` (the
        core's batch values: one decision per distinct projection, audited)."""
        if start == stop:
            return np.zeros(0, dtype=bool)
        return np.asarray(self.core._values(prop).of(self.core.rows(start, stop)), dtype=bool)

    def expand(self, lo: int, hi: int, *, k: int, me: int, stop: Callable[[], bool]) -> Level:
        """The next keys of states ``lo .. hi - 1`` of worker ``me`` of ``k`` (parents as
        global ids; ``stop`` says when to give up, looked at before each run)."""
        core, store = self.core, self.store
        slots, width = core.slots, core.width
        skip = store.get(OVERFLOW)  # a key, not a vector: never expanded
        level = Level()
        rows: list[npt.NDArray[Any]] = []
        parents: list[npt.NDArray[np.int64]] = []
        for start in range(lo, hi, CHUNK):
            if stop():
                level.aborted = True
                break
            end = min(hi, start + CHUNK)
            cand, owner = core._successors(core.rows(start, end))
            if core.orbits is not None:
                cand = core.orbits.canonical(cand)
            if skip is not None and start <= skip < end:
                keep = owner != skip - start
                cand, owner = cand[keep], owner[keep]
            per = np.bincount(owner, minlength=end - start)
            level.stuck += [s for s in (np.flatnonzero(per == 0) + start).tolist() if s != skip]
            level.transitions += int(cand.shape[0])
            ids = (owner.astype(np.int64) + start) * k + me
            over = cand[:, slots] == 1
            if level.overflow < 0 and over.any():
                level.overflow = int(ids[over][0])
            rows.append(np.ascontiguousarray(cand[~over, :slots]))
            parents.append(ids[~over])
        if rows:
            every = np.concatenate(rows)
            first, _ = distinct_rows(every, groups=False)
            level.blob = np.ascontiguousarray(every[first]).view(np.uint8).tobytes()
            level.parents = np.concatenate(parents)[first]
            assert len(level.blob) == first.size * width
        return level
