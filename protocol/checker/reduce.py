"""Model reductions: an exact quotient of a `System` by a state map, and a fixed scheduler.

- `Abstracted` is a `protocol.system.System` whose every state passes through a map on
  state vectors before it is stored. It is exact when the map is a *bisimulation map*:
  states with the same image have the same successors up to the map and satisfy the same
  properties (for example: shift every round number so that the smallest is 0, when the
  protocol only ever compares round numbers). The caller owns that argument; the class only
  applies the map and merges branches that meet. Being a `System`, it works with every tool
  (symmetry reduction, traces, charts, ``rolltrack check``).
- `Scheduled` keeps one action per state, chosen by a function: the Markov chain of one
  memoryless scheduler. Its probabilities are those of the full model whenever every
  scheduler gives the same answer (a *confluent* model, for example deliveries on distinct
  channels that commute); compare with ``objective="min"`` and ``"max"`` on the full model
  where both finish, as the tests do. Under symmetry reduction the explorer calls it on
  canonical states only, so it chooses one action per orbit: still one scheduler.

Examples
--------
Two idle modules whose states are forgotten collapse to one state:

>>> from protocol.automaton import Automaton, Start, stay, uniform
>>> from protocol.checker import explore
>>> from protocol.topology import Topology
>>> class Coin(Automaton[int]):
...     def initial(self): return 0
...     def step(self, state, event):
...         return uniform([(0, ()), (1, ())]) if isinstance(event, Start) else stay(state)
>>> ring = Topology.parse("0.B-1.F")
>>> plain = System(ring, Coin(), ticks=False)
>>> blind = Abstracted(ring, Coin(), abstraction=lambda system, vec: [2] * 2 + vec[2:], ticks=False)
>>> len(explore(plain).graph), len(explore(blind).graph)
(4, 1)
"""

from __future__ import annotations

from collections.abc import Callable, Hashable
from fractions import Fraction
from typing import Any

from protocol.checker.footprints import Vocabulary, system_vocabulary
from protocol.checker.model import OVERFLOW, Action, Branches, Key, Model, Successors
from protocol.system import System

__all__ = ["Abstracted", "Abstraction", "Scheduled", "first_action"]

Abstraction = Callable[[System, list[int]], list[int]]
"""A map on state vectors (see `protocol.system`): the vector of the state's representative."""


class Abstracted(System):
    """A `System` that stores ``abstraction(self, vec)`` in place of every state ``vec``.

    Takes the arguments of `System`, plus ``abstraction`` (keyword).
    """

    def __init__(self, *args: Any, abstraction: Abstraction, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.abstraction = abstraction
        self._images: dict[Key, Key] = {}

    def represent(self, key: Key) -> Key:
        """The stored representative of ``key`` (memoised)."""
        if key == OVERFLOW:
            return key
        found = self._images.get(key)
        if found is None:
            vec = self.decode(key)
            image = self.abstraction(self, vec)
            found = key if image == vec else self.encode(image)
            self._images[key] = found
        return found

    def represent_all(self, branches: Branches) -> Branches:
        """``branches`` with every key replaced by its representative (equal ones merged)."""
        if len(branches) == 1:
            p, key = branches[0]
            return [(p, self.represent(key))]
        merged: dict[Key, Fraction] = {}
        for p, key in branches:
            image = self.represent(key)
            found = merged.get(image)
            merged[image] = p if found is None else found + p
        return [(p, k) for k, p in merged.items()]

    def initial(self) -> Branches:
        return self.represent_all(super().initial())

    def successors(self, key: Key) -> Successors:
        return [(a, self.represent_all(b)) for a, b in super().successors(key)]

    def raw_successors(self, key: Key) -> Successors:
        """The successors before abstraction (for rewards measured on real states)."""
        return super().successors(key)

    def por_vocabulary(self) -> Vocabulary:
        """The footprints of `System`: the map must be a bisimulation that keeps each action
        (the contract above), so actions commute in the quotient when they do in the model."""
        return system_vocabulary(self)

    def next_keys(self, key: Key) -> list[Key] | None:
        """`System.next_keys`, each key replaced by its representative (merged per action)."""
        if self.sampler is not None:
            return None
        out: list[Key] = []
        for keys in self.keys_by_action(self.decode(key)):
            if len(keys) == 1:
                out.append(self.represent(keys[0]))
            else:
                out += dict.fromkeys(self.represent(k) for k in keys)
        return out

    def actions(self, key: Key) -> list[Action]:
        """The actions enabled in the representative ``key`` (those of `System`)."""
        return self.plain_actions(self.decode(key))

    def next(self, key: Key, action: Action) -> Branches:
        """One action's distribution, every next key replaced by its representative."""
        return self.represent_all(self.plain_next(self.decode(key), action))


class _Wrapper:
    """Delegates everything but ``initial`` and ``successors`` to the wrapped model."""

    def __init__(self, model: Model) -> None:
        self.inner = model

    def initial(self) -> Branches:
        return self.inner.initial()

    def successors(self, key: Key) -> Successors:
        return self.inner.successors(key)

    def fairness(self, key: Key, action: Action) -> Hashable | None:
        return self.inner.fairness(key, action)

    def environmental(self, action: Action) -> bool:
        return self.inner.environmental(action)

    def view(self, key: Key) -> Any:
        return self.inner.view(key)

    def describe_action(self, key: Key, action: Action) -> str:
        return self.inner.describe_action(key, action)

    def describe_state(self, key: Key) -> str:
        return self.inner.describe_state(key)

    def __getattr__(self, name: str) -> Any:
        # Anything else (topology, network, channel_ends...) is the wrapped model's.
        return getattr(self.inner, name)


def first_action(key: Key, successors: Successors) -> int:
    """The default choice of `Scheduled`: the first action the model lists."""
    return 0


class Scheduled(_Wrapper):
    """``model`` restricted to one action per state: ``choose(key, successors)`` picks it."""

    def __init__(
        self, model: Model, choose: Callable[[Key, Successors], int] = first_action
    ) -> None:
        super().__init__(model)
        self.choose = choose

    def successors(self, key: Key) -> Successors:
        if self.choose is first_action and hasattr(self.inner, "actions"):
            # One action is computed, not all: `actions` lists them as `successors` does.
            inner: Any = self.inner
            enabled: list[Action] = inner.actions(key)
            return [(enabled[0], inner.next(key, enabled[0]))] if enabled else []
        options = self.inner.successors(key)
        if not options:
            return options
        return [options[self.choose(key, options)]]
