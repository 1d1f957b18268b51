"""Runs one protocol automaton per simulated module: the same object the model checker runs.

The `Bridge` hosts a single `protocol.automaton.Automaton` (pure, so one object serves every
module) and keeps one state per module. Each control period it

1. delivers the messages whose latency has elapsed, as ``Receive(port, msg)`` at the docked
   neighbour's port -- any docked face, not only BACK-FRONT (a message whose connector is
   undocked when it is sent or when it is due is lost, as an infrared message would be, and
   each message is lost with probability ``loss``, drawn from the seeded generator);
2. feeds ``Sense(reading)`` with the module's own sensor reading, if the scenario gives one;
3. feeds ``Tick``.

A step's weighted outcomes are sampled with a seeded ``random.Random``, so a run is
reproducible. Automata are pure, so ``memo=K`` keeps the outcomes of the last K distinct
``(state, event)`` pairs and skips both the step and its outcome check on a repeat (the module
program repeats most of its steps: its probes and hormones are periodic); the sampled run is
the same with or without it. Effects become: ``Send`` a scheduled delivery, ``Actuate`` the
module's joint targets (`Bridge.joints`), ``Note`` an entry in `Bridge.notes`. Every
message's fate is kept in `Bridge.messages` (`MessageEvent`: sent, delivered or lost). The
bridge knows nothing of pybullet: the scenario passes ``neighbour(end) -> End | None``, the
docked face across from ``end`` right now (`sim.model.Loop.neighbour` for simulated modules).

Examples
--------
A three-module ring that passes a token out of BACK, one hop per 10 ms:

>>> from protocol.topology import End, Port
>>> ring = {End(m, Port.BACK): End((m + 1) % 3, Port.FRONT) for m in range(3)}
>>> ring |= {v: k for k, v in ring.items()}
>>> bridge = Bridge(TokenRelay(), 3, neighbour=ring.get, latency=0.01)
>>> bridge.start(0.0)
>>> bridge.command(0, "inject", 0.0)
>>> for step in range(1, 5):
...     bridge.control_step(step * 0.01)
>>> [(round(t, 2), m, note.data) for t, m, note in bridge.notes]
[(0.01, 1, 1), (0.02, 2, 2), (0.03, 0, 3), (0.04, 1, 4)]
"""

from __future__ import annotations

import heapq
import random
from collections import OrderedDict
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Generic, Literal, TypeVar

from protocol.automaton import (
    Actuate,
    Automaton,
    Command,
    Event,
    Note,
    Outcome,
    Outcomes,
    Receive,
    Send,
    Sense,
    Start,
    Tick,
    check_outcomes,
    stay,
)
from protocol.topology import End, Port

__all__ = ["Bridge", "Delivery", "MessageEvent", "Neighbour", "TokenRelay", "sample"]

S = TypeVar("S", bound=Hashable)

Neighbour = Callable[[End], End | None]
"""The docked face across from a module's port right now, or ``None``."""


def sample(outcomes: Outcomes[S], rng: random.Random) -> Outcome[S]:
    """One outcome drawn by its probability (the only one, without drawing, if certain)."""
    if len(outcomes) == 1:
        return outcomes[0]
    draw = Fraction(rng.random())
    total = Fraction(0)
    for outcome in outcomes:
        total += outcome.probability
        if draw < total:
            return outcome
    return outcomes[-1]


@dataclass(frozen=True, order=True, slots=True)
class Delivery:
    """A message in flight: due at ``time`` on ``receiver``'s port, sent from ``sender``."""

    time: float
    sequence: int
    sender: End = field(compare=False)
    receiver: End = field(compare=False)
    msg: Hashable = field(compare=False)


Fate = Literal["sent", "delivered", "lost"]


@dataclass(frozen=True, slots=True)
class MessageEvent:
    """What happened to one message at ``time``: sent, delivered, or lost (and why)."""

    time: float
    fate: Fate
    sender: End
    receiver: End | None
    msg: Hashable
    reason: str = ""
    """For a lost message: ``"undocked"`` (nothing docked at send or delivery) or ``"loss"``."""


class Bridge(Generic[S]):
    """One automaton hosted on ``modules`` simulated modules, wired by docked connectors.

    Parameters
    ----------
    automaton : Automaton
        The protocol every module runs (one pure object; states are kept per module).
    modules : int
        Number of modules.
    neighbour : Neighbour
        The docked face across from a port right now (``None`` if nothing is docked).
    latency : float
        Seconds from a ``Send`` to the ``Receive`` at the neighbour (IR hop delay).
    seed : int
        Seed of the generator that samples weighted outcomes and losses.
    loss : float
        Probability that a message is lost in flight (drawn only when positive, so a lossless
        run samples the same outcomes as before).
    loss_layers : tuple of str
        Lose (with probability ``loss``) only the messages of these layers of a
        `protocol.automaton.Stack` (empty: every message).
    memo : int
        How many distinct ``(state, event)`` steps to remember (0: none). Only for pure
        automata, which every protocol is (`protocol.automaton`).
    """

    def __init__(
        self,
        automaton: Automaton[S],
        modules: int,
        *,
        neighbour: Neighbour,
        latency: float = 0.01,
        seed: int = 0,
        loss: float = 0.0,
        loss_layers: tuple[str, ...] = (),
        memo: int = 0,
    ) -> None:
        if not latency >= 0:
            raise ValueError(f"latency must be non-negative, got {latency}")
        if not 0.0 <= loss <= 1.0:
            raise ValueError(f"loss must be a probability in [0, 1], got {loss}")
        self.automaton = automaton
        self.neighbour = neighbour
        self.latency = latency
        self.loss = loss
        self.loss_layers = frozenset(loss_layers)
        self.rng = random.Random(seed)
        self.messages: list[MessageEvent] = []
        self.states: list[S] = [automaton.initial() for _ in range(modules)]
        self.joints: list[tuple[float, float, float] | None] = [None] * modules
        self.actuations = [0] * modules
        """How many ``Actuate`` effects each module has produced (a repeat of the same angles
        counts: a host that interpolates sees every new step)."""
        self.memo = memo
        self._cache: OrderedDict[tuple[S, Event], Outcomes[S]] = OrderedDict()
        self.notes: list[tuple[float, int, Note]] = []
        self.sent = self.delivered = self.lost = 0
        self.lost_in_flight = 0
        """Messages lost to ``loss`` (the others of `lost` went out of an undocked face)."""
        self._queue: list[Delivery] = []
        self._sequence = 0

    @property
    def modules(self) -> int:
        """Number of hosted modules."""
        return len(self.states)

    def start(self, now: float) -> None:
        """Power every module up (``Start``)."""
        for module in range(self.modules):
            self.feed(module, Start(), now)

    def restart(self, module: int, now: float) -> None:
        """One module reboots: it keeps what its program keeps across a power loss
        (`protocol.automaton.Automaton.reboot`, as the checker's reboot does), then ``Start``;
        messages in flight stay."""
        self.states[module] = self.automaton.reboot(self.states[module])
        self.feed(module, Start(), now)

    def command(self, module: int, cmd: Hashable, now: float) -> None:
        """A remote command to one module."""
        self.feed(module, Command(cmd), now)

    def control_step(
        self, now: float, readings: Sequence[Hashable] | None = None, *, tick: bool = True
    ) -> None:
        """Deliver due messages, then ``Sense`` each module's reading (if any), then ``Tick``
        (unless ``tick`` is false: a tick may span several control periods)."""
        self.deliver_due(now)
        for module in range(self.modules):
            if readings is not None:
                self.feed(module, Sense(readings[module]), now)
            if tick:
                self.feed(module, Tick(), now)

    def deliver_due(self, now: float) -> None:
        """Hand over every message due by ``now`` whose connector is still docked."""
        while self._queue and self._queue[0].time <= now + 1e-12:
            item = heapq.heappop(self._queue)
            if self.neighbour(item.sender) != item.receiver:
                self._lose(now, item.sender, item.receiver, item.msg, "undocked")
                continue
            if self.loss > 0.0 and self._lossy(item.msg) and self.rng.random() < self.loss:
                self.lost_in_flight += 1
                self._lose(now, item.sender, item.receiver, item.msg, "loss")
                continue
            self.delivered += 1
            self.messages.append(
                MessageEvent(now, "delivered", item.sender, item.receiver, item.msg)
            )
            self.feed(item.receiver.module, Receive(item.receiver.port, item.msg), now)

    def feed(self, module: int, event: Event, now: float) -> None:
        """Step ``module``'s automaton on ``event`` and apply the sampled outcome's effects."""
        outcomes = self._step(module, event)
        chosen = sample(outcomes, self.rng)
        self.states[module] = chosen.state
        for effect in chosen.effects:
            if isinstance(effect, Send):
                self._send(End(module, effect.port), effect.msg, now)
            elif isinstance(effect, Actuate):
                self.joints[module] = effect.joints
                self.actuations[module] += 1
            else:
                self.notes.append((now, module, effect))

    def _lossy(self, msg: Hashable) -> bool:
        return not self.loss_layers or getattr(msg, "layer", None) in self.loss_layers

    def _step(self, module: int, event: Event) -> Outcomes[S]:
        key = (self.states[module], event)
        if self.memo:
            found = self._cache.get(key)
            if found is not None:
                self._cache.move_to_end(key)
                return found
        outcomes = self.automaton.step(key[0], event)
        check_outcomes(outcomes, where=f"{self.automaton.name}.step on module {module}")
        if self.memo:
            self._cache[key] = outcomes
            if len(self._cache) > self.memo:
                self._cache.popitem(last=False)
        return outcomes

    def _lose(self, now: float, sender: End, receiver: End | None, msg: Hashable, why: str) -> None:
        self.lost += 1
        self.messages.append(MessageEvent(now, "lost", sender, receiver, msg, why))

    def _send(self, sender: End, msg: Hashable, now: float) -> None:
        self.sent += 1
        receiver = self.neighbour(sender)
        self.messages.append(MessageEvent(now, "sent", sender, receiver, msg))
        if receiver is None:
            self._lose(now, sender, None, msg, "undocked")
            return
        self._sequence += 1
        heapq.heappush(
            self._queue, Delivery(now + self.latency, self._sequence, sender, receiver, msg)
        )


class TokenRelay(Automaton[int | None]):
    """A toy protocol: a token received on FRONT leaves BACK with its hop count plus one.

    The command ``"inject"`` creates a token (hop 0) at a module. Each module notes the hop
    count it received (``Note("hop", k)``), so a test can follow the token round a loop.
    """

    name = "token"

    def initial(self) -> int | None:
        return None

    def step(self, state: int | None, event: Event) -> Outcomes[int | None]:
        if isinstance(event, Command) and event.cmd == "inject":
            return stay(0, Send(Port.BACK, 0))
        if isinstance(event, Receive) and event.port is Port.FRONT and isinstance(event.msg, int):
            hop = event.msg + 1
            return stay(hop, Note("hop", hop), Send(Port.BACK, hop))
        return stay(state)

    def describe(self, state: int | None) -> str:
        return "idle" if state is None else f"saw hop {state}"
