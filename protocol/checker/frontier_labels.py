"""Property values of many states at once, evaluated once per distinct part they read.

The numpy core (`protocol.checker.frontier`) adds states by the thousand; evaluating every
property on every one of them (a `protocol.view.View` and a predicate call each) would cost
more than finding them. `Values` evaluates a predicate on a `Traced` view, which notes the
slots of the state vector it reads (``modules``: the module slots, ``channel(ch)``: that
channel's slot, ``topology``: the link mask, ``vec``: every slot, and so on), and remembers
the answer under the values of those slots. A predicate that reads the state only through its
view and has no other input (a pure function of the view, as every property here is) reads
the same slots and answers the same on every state that agrees with it on the slots it
read, so each other state is answered from the table: the values of its slots for a read set
met before, looked up once per distinct combination in a batch.

Only for models whose ``view`` is `protocol.system.System.view` (a `View` of the decoded
vector); any other model's views are evaluated state by state.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable
from typing import Any

import numpy as np
import numpy.typing as npt

from protocol.checker.frontier_tables import distinct_rows
from protocol.checker.properties import Property
from protocol.topology import End, Topology
from protocol.view import View, Viewed

__all__ = ["AUDIT", "Bools", "ReadsError", "Traced", "Values", "declared"]

Bools = npt.NDArray[np.bool_]


class Traced(View):
    """A `View` that notes which slots of the vector its reader looked at (`read`)."""

    __slots__ = ("_vec", "read")

    def __init__(self, system: Viewed, vec: list[int]) -> None:
        self.read: set[int] = set()
        super().__init__(system, vec)  # the vector goes through the setter

    @property
    def vec(self) -> list[int]:
        """Every slot (all are noted)."""
        self.read.update(range(len(self._vec)))
        return self._vec

    @vec.setter
    def vec(self, value: list[int]) -> None:
        self._vec = value

    def _plain(self, slots: range | list[int]) -> View:
        self.read.update(slots)
        return View(self.system, self._vec)

    @property
    def modules(self) -> tuple[Any, ...]:
        return self._plain(range(self.system.n)).modules

    def running(self, module: int) -> bool:
        return self._plain([module]).running(module)

    @property
    def topology(self) -> Topology:
        layout = self.system.layout
        return self._plain(range(layout.mask_slot, layout.budget_slot)).topology

    def channel(self, ch: int) -> tuple[Any, ...]:
        return self._plain([self.system.n + ch]).channel(ch)

    def in_flight(self) -> list[tuple[End, End, Any]]:
        n = self.system.n
        return self._plain(range(n, n + self.system.channels)).in_flight()

    @property
    def budgets(self) -> tuple[int, ...]:
        layout = self.system.layout
        return self._plain(range(layout.budget_slot, layout.world_slot)).budgets

    @property
    def world(self) -> tuple[int, ...]:
        layout = self.system.layout
        return self._plain(range(layout.world_slot, layout.slots)).world

    @property
    def settled_environment(self) -> bool:
        layout = self.system.layout
        return self._plain(range(layout.budget_slot, layout.world_slot)).settled_environment


ADAPT = 4096
"""States a traced property is evaluated on before `Values` judges its table: when the
predicate ran on more than half of them (it reads nearly everything, so states rarely share
what it read), the table is dropped and the predicate runs on plain views, state by state."""


AUDIT = 2000
"""States on which a property read through its declaration (`Values`) is also evaluated
directly (then 1 in 97), so that a declaration that says too little is caught."""


class ReadsError(ValueError):
    """A property's `protocol.checker.properties.Reads` declaration says less than it reads."""


def declared(prop: Property) -> tuple[bool, Callable[[Any], Hashable] | None]:
    """Whether ``prop`` declares that it reads only the modules' states, and the projection
    of one module's state it reads them through (None: it reads nothing); False when it
    declares nothing or reads more (channels, messages, links, the environment)."""
    reads = prop.reads
    if reads is None or reads.messages is not None:
        return False, None
    if reads.channels or reads.topology or reads.environment:
        return False, None
    return True, reads.modules


class Values:
    """The values of one property's predicate on rows of state vectors (see the module
    docstring); ``traced`` False (or a table that does not pay: `ADAPT`) evaluates
    ``view(vec)`` (the model's view of a state vector) state by state instead.

    A property that declares it reads only each module's state through a projection
    (``reads=Reads(modules=f)``, as partial-order reduction uses it) is evaluated once per
    distinct tuple of projections: a table from each local state id to the class of its
    projection, built as the states table grows (``f`` runs once per local state). On the
    first `AUDIT` states (then 1 in 97) the predicate runs on the state itself too, and a
    difference raises `ReadsError`.
    """

    def __init__(
        self,
        prop: Property,
        system: Viewed,
        view: Callable[[list[int]], Any],
        *,
        traced: bool,
    ) -> None:
        self.prop, self.system, self.view, self.traced = prop, system, view, traced
        self.known: dict[tuple[int, ...], dict[bytes, bool]] = {}
        self.evaluated = 0
        """How many times the predicate ran."""
        self.seen = 0
        """How many states it was asked about."""
        self.projected, self.projection = declared(prop) if traced else (False, None)
        self.classes: dict[Hashable, int] = {}
        self.class_of = np.zeros(16, dtype=np.int64)
        self.classified = 0
        self.answers: dict[bytes, bool] = {}

    def _evaluate(self, row: npt.NDArray[Any]) -> tuple[tuple[int, ...], bool]:
        self.evaluated += 1
        vec: list[int] = row.tolist()
        seen = Traced(self.system, vec)
        holds = bool(self.prop.predicate(seen))
        return tuple(sorted(seen.read)), holds

    def of(self, rows: npt.NDArray[Any]) -> Bools:
        """The predicate's value on each row."""
        count = rows.shape[0]
        self.seen += count
        if not self.traced:
            self.evaluated += count
            predicate, view = self.prop.predicate, self.view
            return np.fromiter(
                (bool(predicate(view(vec))) for vec in rows.tolist()), dtype=bool, count=count
            )
        if self.projected:
            return self._projected(rows)
        before = self.evaluated
        out = self._traced(rows)
        if self.seen >= ADAPT and self.evaluated - before > count // 2:
            self.traced, self.known = False, {}
        return out

    def _projected(self, rows: npt.NDArray[Any]) -> Bools:
        n, count = self.system.n, rows.shape[0]
        if self.projection is None:
            classes = np.zeros((count, 0), dtype=np.int64)
        else:
            sids = rows[:, :n].astype(np.int64)
            self._classify(int(sids.max()) + 1 if count else 0)
            classes = self.class_of[sids]
        first, groups = distinct_rows(classes)
        values = np.zeros(first.size, dtype=bool)
        for g, f in enumerate(first.tolist()):
            key = classes[f].tobytes()
            found = self.answers.get(key)
            if found is None:
                found = self.answers[key] = self._direct(rows[f])
            values[g] = found
        out: Bools = values[groups]
        start = self.seen - count
        at = np.arange(start, start + count)
        for k in np.flatnonzero((at < AUDIT) | (at % 97 == 0)).tolist():
            if self._direct(rows[k]) != out[k]:
                raise ReadsError(
                    f"property {self.prop.name!r} reads more than its `reads` declares: two "
                    "states alike in what it declares get different values (check it with "
                    "`core` python, or declare what it reads)"
                )
        return out

    def _direct(self, row: npt.NDArray[Any]) -> bool:
        self.evaluated += 1
        return bool(self.prop.predicate(View(self.system, row.tolist())))

    def _classify(self, sids: int) -> None:
        """Extend the table of projection classes to local state ids below ``sids``."""
        if sids <= self.classified:
            return
        assert self.projection is not None
        if sids > self.class_of.size:
            grown = np.zeros(max(sids, 2 * self.class_of.size), dtype=np.int64)
            grown[: self.classified] = self.class_of[: self.classified]
            self.class_of = grown
        values, classes, project = self.system.steps.states.values, self.classes, self.projection
        for sid in range(self.classified, sids):
            self.class_of[sid] = classes.setdefault(project(values[sid]), len(classes))
        self.classified = sids

    def _traced(self, rows: npt.NDArray[Any]) -> Bools:
        out = np.zeros(rows.shape[0], dtype=bool)
        todo = np.arange(rows.shape[0])
        for cols, memo in self.known.items():  # read sets met before
            if not todo.size:
                break
            part = np.ascontiguousarray(rows[todo][:, list(cols)])
            first, inverse = distinct_rows(part)
            hit = np.zeros(first.size, dtype=bool)
            val = np.zeros(first.size, dtype=bool)
            for g, f in enumerate(first.tolist()):
                found = memo.get(part[f].tobytes())
                if found is not None:
                    hit[g], val[g] = True, found
            resolved = hit[inverse]
            out[todo[resolved]] = val[inverse][resolved]
            todo = todo[~resolved]
        while todo.size:
            # Evaluate the first state left, then one state of each distinct combination of
            # the slots it read: one that read no more than those answers for its group.
            cols, first_holds = self._evaluate(rows[todo[0]])
            part = np.ascontiguousarray(rows[todo][:, list(cols)])
            first, inverse = distinct_rows(part)
            done = np.zeros(first.size, dtype=bool)
            val = np.zeros(first.size, dtype=bool)
            for g, f in enumerate(first.tolist()):
                read, holds = (cols, first_holds) if f == 0 else self._evaluate(rows[todo[f]])
                self.known.setdefault(read, {})[rows[todo[f]][list(read)].tobytes()] = holds
                done[g], val[g] = set(read) <= set(cols), holds
            whole = done[inverse]
            out[todo[whole]] = val[inverse][whole]
            out[todo[first[~done]]] = val[~done]  # the representatives are answered
            whole[first] = True
            todo = todo[~whole]
        return out
