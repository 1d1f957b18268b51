"""What properties see of one global state of a `System`: modules, channels, topology."""

from __future__ import annotations

from typing import Any, Protocol

from protocol.interning import LocalSteps
from protocol.slots import NOT_STARTED_ID
from protocol.topology import End, Topology
from protocol.wiring import Wired

__all__ = ["View", "Viewed"]


class Viewed(Wired, Protocol):
    """What a `View` reads of its system (every `protocol.system.System` offers it)."""

    @property
    def steps(self) -> LocalSteps:
        """The interned tables."""

    @property
    def world_slot(self) -> int:
        """The first world slot."""

    def topology_of(self, mask: int) -> Topology:
        """The topology of the links present in a link mask."""

    def channel_ends(self, ch: int) -> tuple[End, End]:
        """The sending and receiving end of a directed channel."""


class View:
    """One global state as properties see it: module states, channels, topology, budgets."""

    __slots__ = ("system", "vec")

    def __init__(self, system: Viewed, vec: list[int]) -> None:
        self.system, self.vec = system, vec

    @property
    def modules(self) -> tuple[Any, ...]:
        """Local states (`CRASHED` or `NOT_STARTED` for modules not running)."""
        values = self.system.steps.states.values
        return tuple(values[i] for i in self.vec[: self.system.n])

    def running(self, module: int) -> bool:
        return self.vec[module] > NOT_STARTED_ID

    @property
    def topology(self) -> Topology:
        return self.system.topology_of(self.system.layout.mask(self.vec))

    def channel(self, ch: int) -> tuple[Any, ...]:
        """Messages in directed channel ``ch``, oldest first (FIFO)."""
        system = self.system
        steps = system.steps
        content = steps.contents.values[self.vec[system.n + ch]]
        mids = [e[0] for e in content] if system.network.timed else list(content)
        return tuple(steps.messages.values[m] for m in mids)

    def in_flight(self) -> list[tuple[End, End, Any]]:
        """Every message in flight as (from end, to end, message)."""
        s = self.system
        return [(*s.channel_ends(ch), msg) for ch in range(s.channels) for msg in self.channel(ch)]

    @property
    def budgets(self) -> tuple[int, ...]:
        """Remaining environment budgets (changes, crashes, senses, commands)."""
        return self.system.layout.budgets(self.vec)

    @property
    def world(self) -> tuple[int, ...]:
        """The world slots (none unless the system has them)."""
        return self.system.layout.world(self.vec)

    @property
    def settled_environment(self) -> bool:
        """True when the environment can act no more."""
        return not any(self.budgets)
