"""The one interface every protocol implements: a pure, weighted step function per module.

A module is anonymous: its automaton sees its own ports and the events that reach it, never a
global id. One pure function does all the work::

    step(state, event) -> outcomes   # one or more (probability, new_state, effects)

Randomness is never drawn inside a protocol. A step that flips a coin returns several weighted
outcomes: the checker explores all of them, Hypothesis draws among them, the Markov analysis
weighs them and the simulator samples them with a seeded generator. States, messages and
effects are frozen and hashable.

Events: `Start`, `Receive` (a message on a port), `Tick` (the local clock), `Sense` (a sensor
reading), `Command` (a remote command) and `Update` (a value published by another layer of the
same module, see `Stack`). Effects: `Send` (a message out of a port), `Actuate` (joint angles)
and `Note` (an observable annotation, kept in traces).

Examples
--------
A one-bit coin that a `Tick` flips at random:

>>> class Coin(Automaton[int]):
...     name = "coin"
...     def initial(self) -> int:
...         return 0
...     def step(self, state: int, event: Event) -> Outcomes[int]:
...         if isinstance(event, Tick):
...             return uniform([(0, ()), (1, (Note("flip"),))])
...         return stay(state)
>>> [(str(o.probability), o.state) for o in Coin().step(0, Tick())]
[('1/2', 0), ('1/2', 1)]
"""

from __future__ import annotations

import abc
from collections.abc import Hashable, Iterable, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, Generic, NamedTuple, TypeAlias, TypeVar

from protocol.topology import Port

__all__ = [
    "Actuate",
    "Automaton",
    "AutomatonError",
    "Command",
    "Effect",
    "Event",
    "Note",
    "Outcome",
    "Outcomes",
    "Receive",
    "Send",
    "Sense",
    "Stack",
    "Start",
    "Tick",
    "Update",
    "check_outcomes",
    "stay",
    "uniform",
]

S = TypeVar("S", bound=Hashable)
T = TypeVar("T", bound=Hashable)


class AutomatonError(ValueError):
    """A protocol broke the interface: bad probabilities, unhashable state, unknown layer."""


# -- events -----------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Start:
    """The module powers up (or restarts after a crash)."""


@dataclass(frozen=True, slots=True)
class Receive:
    """A message arrived on ``port``."""

    port: Port
    msg: Hashable


@dataclass(frozen=True, slots=True)
class Tick:
    """One tick of the module's local clock."""


@dataclass(frozen=True, slots=True)
class Sense:
    """A sensor reading (for example a discretised accelerometer orientation)."""

    reading: Hashable


@dataclass(frozen=True, slots=True)
class Command:
    """A remote command (for example TURN or ROLL)."""

    cmd: Hashable


@dataclass(frozen=True, slots=True)
class Update:
    """Another layer of the same module published a new value (see `Stack`)."""

    layer: str
    value: Hashable


Event: TypeAlias = Start | Receive | Tick | Sense | Command | Update


# -- effects ----------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Send:
    """Send ``msg`` out of ``port`` (lost if nothing is docked there)."""

    port: Port
    msg: Hashable


@dataclass(frozen=True, slots=True)
class Actuate:
    """Drive the joints to ``(pitch, roll, yaw)`` in degrees."""

    joints: tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class Note:
    """An observable annotation (``"leader"``, ``"in-loop"``...), shown in traces."""

    kind: str
    data: Hashable = None


Effect: TypeAlias = Send | Actuate | Note


class Outcome(NamedTuple, Generic[S]):
    """One weighted result of a step."""

    probability: Fraction
    state: S
    effects: tuple[Effect, ...]


Outcomes: TypeAlias = tuple[Outcome[S], ...]


def stay(state: S, *effects: Effect) -> Outcomes[S]:
    """The single certain outcome: ``state`` with ``effects``."""
    return (Outcome(Fraction(1), state, tuple(effects)),)


def uniform(choices: Sequence[tuple[S, tuple[Effect, ...]]]) -> Outcomes[S]:
    """Equally likely outcomes, one per ``(state, effects)`` choice (equal ones merged)."""
    if not choices:
        raise AutomatonError("uniform() needs at least one choice")
    weight = Fraction(1, len(choices))
    merged: dict[tuple[S, tuple[Effect, ...]], Fraction] = {}
    for choice in choices:
        merged[choice] = merged.get(choice, Fraction(0)) + weight
    return tuple(Outcome(p, s, e) for (s, e), p in merged.items())


def check_outcomes(outcomes: Outcomes[Any], *, where: str = "step") -> None:
    """Raise `AutomatonError` unless ``outcomes`` is a non-empty distribution of hashables."""
    if not outcomes:
        raise AutomatonError(f"{where} returned no outcome")
    total = Fraction(0)
    for o in outcomes:
        if not isinstance(o.probability, Fraction | int) or o.probability <= 0:
            raise AutomatonError(
                f"{where} returned probability {o.probability!r}; use Fractions > 0"
            )
        total += o.probability
        try:
            hash(o.state)
            hash(o.effects)
        except TypeError as err:
            raise AutomatonError(f"{where} returned an unhashable state or effect: {err}") from None
    if total != 1:
        raise AutomatonError(f"{where} returned probabilities summing to {total}, not 1")


class Automaton(abc.ABC, Generic[S]):
    """A protocol run by every module alike: an initial state and a pure step function.

    Subclasses hold their parameters (timeouts, id ranges...) as attributes set in
    ``__init__``; they are part of the protocol, never hidden constants. ``name`` tags the
    layer's messages when automata are stacked.
    """

    name: str = "automaton"

    sends_on: frozenset[Port] | None = None
    """The ports this automaton may ever send on (None: any). A declaration, checked by
    `protocol.system.System` on every step it memoises; partial-order reduction
    (`protocol.checker.por`) uses it to know which channels can never fill."""

    @abc.abstractmethod
    def initial(self) -> S:
        """The state before `Start`; the same for every module (modules are anonymous)."""

    @abc.abstractmethod
    def step(self, state: S, event: Event) -> Outcomes[S]:
        """React to ``event``: one or more weighted outcomes."""

    def reboot(self, state: S) -> S:
        """What survives a power loss in ``state``: the state a reboot starts from (then
        `Start`). Default: nothing, the initial state. A layer that keeps some of its state in
        non-volatile memory returns it here (the recovery's progress, say); the checker's
        reboot and the simulator's take it alike."""
        return self.initial()

    def publish(self, state: S) -> Hashable:
        """The value other layers of the module see (default: nothing)."""
        return None

    def describe(self, state: S) -> str:
        """A short text for traces and charts."""
        return repr(state)


# -- composition ------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Tagged:
    """A message of one layer of a `Stack`, tagged with the layer's name."""

    layer: str
    msg: Hashable


class Stack(Automaton[tuple[Hashable, ...]]):
    """Several automata side by side in one module, lowest layer first.

    - `Receive` of a `Tagged` message goes to the layer it names (others ignore it); the
      layer's `Send` effects leave tagged with its name.
    - `Start`, `Tick`, `Sense` and `Command` reach every layer, lowest first; their outcomes
      combine as a product (probabilities multiply).
    - After a layer steps, if its `Automaton.publish` value changed, every *higher* layer
      receives ``Update(name, value)`` at once, in the same step, and so does every lower
      layer that ``feedback`` names as listening to it (``(source, listener)`` pairs). Without
      feedback information flows up only, so a step always ends; with it, a chain of updates
      longer than `Stack.max_chain` raises `AutomatonError` (layers that never settle).
    - An `Update` from outside the stack (a layer name it does not hold: an oracle of the
      checker, a sensor driver) reaches every layer, lowest first, like `Sense`.

    Examples
    --------
    A layer above asks one below to count, and hears the count: the two settle in one step.

    >>> class Counter(Automaton[int]):
    ...     name = "counter"
    ...     def initial(self) -> int: return 0
    ...     def publish(self, state: int) -> Hashable: return state
    ...     def step(self, state: int, event: Event) -> Outcomes[int]:
    ...         asked = isinstance(event, Update) and event.layer == "boss" and event.value
    ...         return stay(state + 1 if asked else state)
    >>> class Boss(Automaton[bool]):
    ...     name = "boss"
    ...     def initial(self) -> bool: return False
    ...     def publish(self, state: bool) -> Hashable: return state
    ...     def step(self, state: bool, event: Event) -> Outcomes[bool]:
    ...         if isinstance(event, Command): return stay(True)
    ...         if isinstance(event, Update) and event.layer == "counter": return stay(False)
    ...         return stay(state)
    >>> stack = Stack([Counter(), Boss()], feedback=[("boss", "counter")])
    >>> stack.step(stack.initial(), Command("go"))[0].state
    (1, False)
    """

    name = "stack"

    def __init__(
        self, layers: Iterable[Automaton[Any]], *, feedback: Iterable[tuple[str, str]] = ()
    ) -> None:
        self.layers: tuple[Automaton[Any], ...] = tuple(layers)
        names = [layer.name for layer in self.layers]
        if len(set(names)) != len(names):
            raise AutomatonError(f"stacked layers need distinct names, got {names}")
        self.name = "+".join(names)
        self._index = {name: i for i, name in enumerate(names)}
        self.feedback: tuple[tuple[str, str], ...] = tuple(feedback)
        listeners: list[list[int]] = [list(range(i + 1, len(names))) for i in range(len(names))]
        for source, listener in self.feedback:
            for name in (source, listener):
                if name not in self._index:
                    raise AutomatonError(f"feedback names no layer {name!r} (layers: {names})")
            s, t = self._index[source], self._index[listener]
            if t >= s:
                raise AutomatonError(
                    f"feedback ({source!r}, {listener!r}) must run down the stack: "
                    f"{listener!r} already hears {source!r}"
                )
            listeners[s].append(t)
        self._listeners = tuple(tuple(ls) for ls in listeners)
        self.max_chain = 2 * len(names) * (1 + len(self.feedback))
        """The longest chain of updates one event may set off before the stack gives up."""

    def initial(self) -> tuple[Hashable, ...]:
        return tuple(layer.initial() for layer in self.layers)

    def publish(self, state: tuple[Hashable, ...]) -> Hashable:
        return tuple(layer.publish(s) for layer, s in zip(self.layers, state, strict=True))

    def reboot(self, state: tuple[Hashable, ...]) -> tuple[Hashable, ...]:
        return tuple(layer.reboot(s) for layer, s in zip(self.layers, state, strict=True))

    def describe(self, state: tuple[Hashable, ...]) -> str:
        return " | ".join(layer.describe(s) for layer, s in zip(self.layers, state, strict=True))

    def step(self, state: tuple[Hashable, ...], event: Event) -> Outcomes[tuple[Hashable, ...]]:
        starts: list[tuple[int, Event]]
        if isinstance(event, Receive):
            if not isinstance(event.msg, Tagged) or event.msg.layer not in self._index:
                return stay(state)
            first = self._index[event.msg.layer]
            starts = [(first, Receive(event.port, event.msg.msg))]
        elif isinstance(event, Update) and event.layer in self._index:
            starts = []
        else:
            starts = [(i, event) for i in range(len(self.layers))]
        results: list[tuple[Fraction, tuple[Hashable, ...], tuple[Effect, ...]]] = [
            (Fraction(1), state, ())
        ]
        for i, ev in starts:
            results = [r for prior in results for r in self._run_layer(prior, i, ev, 0)]
        merged: dict[tuple[tuple[Hashable, ...], tuple[Effect, ...]], Fraction] = {}
        for p, s, e in results:
            merged[(s, e)] = merged.get((s, e), Fraction(0)) + p
        return tuple(Outcome(p, s, e) for (s, e), p in merged.items())

    def _run_layer(
        self,
        prior: tuple[Fraction, tuple[Hashable, ...], tuple[Effect, ...]],
        index: int,
        event: Event,
        depth: int,
    ) -> list[tuple[Fraction, tuple[Hashable, ...], tuple[Effect, ...]]]:
        if depth > self.max_chain:
            raise AutomatonError(
                f"{self.name}: updates between layers did not settle after {self.max_chain} "
                f"steps (feedback {list(self.feedback)})"
            )
        p0, states, effects0 = prior
        layer = self.layers[index]
        before = layer.publish(states[index])
        out = []
        for o in layer.step(states[index], event):
            states1 = (*states[:index], o.state, *states[index + 1 :])
            effects = effects0 + tuple(self._tag(layer.name, e) for e in o.effects)
            branch = [(p0 * o.probability, states1, effects)]
            after = layer.publish(o.state)
            if after != before:
                update = Update(layer.name, after)
                for other in self._listeners[index]:
                    branch = [
                        r for b in branch for r in self._run_layer(b, other, update, depth + 1)
                    ]
            out.extend(branch)
        return out

    @staticmethod
    def _tag(name: str, effect: Effect) -> Effect:
        return Send(effect.port, Tagged(name, effect.msg)) if isinstance(effect, Send) else effect
