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

from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

from protocol.checker.frontier_tables import distinct_rows
from protocol.checker.properties import Property
from protocol.topology import End, Topology
from protocol.view import View, Viewed

__all__ = ["Bools", "Traced", "Values"]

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


class Values:
    """The values of one property's predicate on rows of state vectors (see the module
    docstring); ``traced`` False (or a table that does not pay: `ADAPT`) evaluates
    ``view(vec)`` (the model's view of a state vector) state by state instead."""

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
        before = self.evaluated
        out = self._traced(rows)
        if self.seen >= ADAPT and self.evaluated - before > count // 2:
            self.traced, self.known = False, {}
        return out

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
