"""What the checker needs from a model: initial states, weighted successors, fairness, views.

A model is a transition system whose states are opaque hashable *keys*. In a state, each
enabled `Action` is a scheduler choice (nondeterminism); each action leads to a distribution
over next keys (probability). That makes every model a Markov decision process; a model where
every state has at most one action is a Markov chain.

Actions are data, not closures: a delivery names its channel, a tick its module, so what an
action touches stays visible (the door for partial-order reduction stays open).

`protocol.system.System` is the model of modules running an automaton over a network; toy
models in the tests implement this protocol directly.
"""

from __future__ import annotations

import enum
from collections.abc import Hashable, Sequence
from fractions import Fraction
from typing import Any, NamedTuple, Protocol, TypeAlias

__all__ = ["OVERFLOW", "Action", "ActionKind", "Branches", "Key", "Model", "Successors"]

Key: TypeAlias = Hashable


class ActionKind(enum.StrEnum):
    """The vocabulary of actions: what a scheduler choice does (a `str`, so ``"deliver"``
    compares equal to `ActionKind.DELIVER`).

    Module actions: ``DELIVER`` (channel ``a``, message index ``b``), ``TICK`` (module ``a``;
    ``a = -1``: the global tick of discrete time), ``START`` (module ``a``). Network faults:
    ``DROP``, ``DUP`` (channel, index). Environment: ``ATTACH``/``DETACH`` (link), ``CRASH``,
    ``RESTART`` (module), ``SENSE`` (module, reading), ``COMMAND`` (module or -1, command).
    The world of `specs.world`: ``FALL`` (side), ``TIP``, ``LAND``, ``LOSE``, ``DUPLICATE``
    (channel), ``REBOOT`` (module). `protocol.checker.por` gives each its footprint.
    """

    DELIVER = "deliver"
    TICK = "tick"
    START = "start"
    DROP = "drop"
    DUP = "dup"
    ATTACH = "attach"
    DETACH = "detach"
    CRASH = "crash"
    RESTART = "restart"
    SENSE = "sense"
    COMMAND = "command"
    FALL = "fall"
    TIP = "tip"
    LAND = "land"
    LOSE = "lose"
    DUPLICATE = "duplicate"
    REBOOT = "reboot"


class Action(NamedTuple):
    """One scheduler choice: ``kind`` plus up to two integer arguments (channel, module...)."""

    kind: str
    a: int = -1
    b: int = -1


Branches: TypeAlias = Sequence[tuple[Fraction, Key]]
Successors: TypeAlias = Sequence[tuple[Action, Branches]]

OVERFLOW: Key = ("<channel overflow>",)
"""A successor key meaning "this step overfilled a channel": reported as a violation."""


class Model(Protocol):
    """The interface every checker, simulator and Markov analysis drives."""

    def initial(self) -> Branches:
        """The initial distribution over keys."""
        ...

    def successors(self, key: Key) -> Successors:
        """Every enabled action with its distribution over next keys (in a fixed order)."""
        ...

    def fairness(self, key: Key, action: Action) -> Hashable | None:
        """The weak-fairness class of ``action`` in ``key``, or None when it need not happen."""
        ...

    def environmental(self, action: Action) -> bool:
        """True for environment actions (topology change, crash, sensor, command)."""
        ...

    def view(self, key: Key) -> Any:
        """The object property predicates are evaluated on."""
        ...

    def describe_action(self, key: Key, action: Action) -> str:
        """A short text for traces."""
        ...

    def describe_state(self, key: Key) -> str:
        """A short text for traces."""
        ...
