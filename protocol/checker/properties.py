"""Property kinds: named predicates over a model's views, as data.

- `always`: the predicate holds in every reachable state (safety; shortest counterexample).
- `sometimes`: it holds in some reachable state (non-vacuity; shortest witness).
- `eventually`: on every weakly fair run it holds at some point (liveness; a lasso if not).
- `stabilises`: on every weakly fair run it holds from some point on, for ever (a lasso that
  keeps returning to a violating state if not). Environment actions have budgets, so every
  run has a last one: this is "eventually and for ever after the last environment action".
- `deadlock`: every reachable state without successors satisfies the predicate (which says
  when stopping is fine, for example at quiescence).

Runs are weakly fair: an action class (delivery on a channel, a module's tick) that stays
enabled is eventually taken. Environment actions, losses and duplications are never forced.
Probabilistic branches count as nondeterministic here; `protocol.checker.markov` weighs them.
"""

from __future__ import annotations

import enum
from collections.abc import Callable, Hashable
from dataclasses import dataclass
from typing import Any

__all__ = [
    "Kind",
    "Property",
    "Reads",
    "always",
    "deadlock",
    "eventually",
    "sometimes",
    "stabilises",
    "whole",
]


class Kind(enum.Enum):
    ALWAYS = "always"
    SOMETIMES = "sometimes"
    EVENTUALLY = "eventually"
    STABILISES = "stabilises"
    DEADLOCK = "deadlock"

    @property
    def liveness(self) -> bool:
        return self in (Kind.EVENTUALLY, Kind.STABILISES)


@dataclass(frozen=True)
class Reads:
    """What a property's predicate reads of a state (for partial-order reduction).

    ``modules``: a function of one module's local state (`protocol.system.CRASHED` and
    `NOT_STARTED` included) such that the predicate depends on the modules only through
    these values (None: it reads no module); ``messages``: a function of one message such
    that the predicate depends on the channels only through the multiset of its values that
    are not None, over every message in flight (so a message mapped to None is invisible);
    ``channels``: everything in flight (order and ages included); ``topology``: the links
    present; ``environment``: the budgets and world slots (such as
    the loop's pose). A wrong declaration makes the reduction unsound: the tests compare
    every declared property's verdicts with and without it.
    """

    modules: Callable[[Any], Hashable] | None = None
    messages: Callable[[Any], Hashable] | None = None
    channels: bool = False
    topology: bool = False
    environment: bool = False


def whole(state: Any) -> Any:
    """The identity projection: the predicate may read every part of a module's state."""
    return state


@dataclass(frozen=True)
class Property:
    """A named predicate of a given kind; ``doc`` says in words what it means.

    ``reads`` says what the predicate reads (`Reads`); None means anything, which makes
    every action visible to it (partial-order reduction then keeps every action).
    """

    kind: Kind
    name: str
    predicate: Callable[[Any], bool]
    doc: str = ""
    reads: Reads | None = None

    def __call__(self, view: Any) -> bool:
        return bool(self.predicate(view))


def always(
    name: str, predicate: Callable[[Any], bool], doc: str = "", *, reads: Reads | None = None
) -> Property:
    return Property(Kind.ALWAYS, name, predicate, doc, reads)


def sometimes(
    name: str, predicate: Callable[[Any], bool], doc: str = "", *, reads: Reads | None = None
) -> Property:
    return Property(Kind.SOMETIMES, name, predicate, doc, reads)


def eventually(
    name: str, predicate: Callable[[Any], bool], doc: str = "", *, reads: Reads | None = None
) -> Property:
    return Property(Kind.EVENTUALLY, name, predicate, doc, reads)


def stabilises(
    name: str, predicate: Callable[[Any], bool], doc: str = "", *, reads: Reads | None = None
) -> Property:
    return Property(Kind.STABILISES, name, predicate, doc, reads)


def deadlock(
    name: str, allowed: Callable[[Any], bool] = lambda _: False, doc: str = ""
) -> Property:
    """No reachable state is stuck unless ``allowed`` says stopping there is fine.

    Partial-order reduction keeps every reachable state without successors, so ``allowed``
    needs no declaration of what it reads.
    """
    return Property(Kind.DEADLOCK, name, allowed, doc)
