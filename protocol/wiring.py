"""How a `protocol.system.System` is wired: its channels, routes, and the layout of its states.

Two public, immutable objects, built once per system and read by everything that looks
inside its states (views, narration, symmetry, partial-order footprints):

- `Wiring`: the *potential links* (the topology's links, then the environment's attachable
  ones), for each directed channel its sending and receiving `End`, the channels out of each
  ``(module, port)``, which links may attach or detach, and whether routes are static.
  Potential link ``l`` has two directed channels: ``2l`` carries messages from ``link.a`` to
  ``link.b``, ``2l + 1`` back.
- `Layout`: where each part of a global state sits in its vector of small integers, and how
  the vector is packed into a ``bytes`` key::

      [module 0 .. n-1 | channel 0 .. 2L-1 | link-mask words | budgets (only if any) | world]

  Module slots hold indices into the table of local states, channel slots indices into the
  table of channel contents (``protocol.slots.EMPTY`` for an empty channel), the link mask
  says which potential links are present (bit ``l`` for link ``l``, split into words of the
  packed width), the four budgets are the environment's remaining (changes, crashes, senses,
  commands), and the world slots hold values no module owns (`specs.world.WorldSystem`).

Neither imports `protocol.system`; both are plain data with a few pure methods. `Wired` is
what a system offers besides them, as a `typing.Protocol`: modules that read a system's
states type against it (or a protocol extending it), so none needs to import the system.

Examples
--------
>>> from protocol.network import Environment
>>> from protocol.topology import Topology
>>> ring = Topology.parse("0.B-1.F 1.B-2.F 2.B-0.F")
>>> wiring = Wiring.of(ring, Environment())
>>> wiring.channels, str(wiring.links[0]), [str(end) for end in wiring.channel_ends(1)]
(6, '0.F-2.B', ['2.B', '0.F'])
>>> wiring.channels_from(0)  # out of 0.F (channel 0) and 0.B (channel 2)
(0, 2)
>>> layout = Layout.of(wiring, modules=3, budgets=False)
>>> layout.slots, layout.mask_slot
(10, 9)
>>> vec = [2, 2, 2] + [0] * 6 + [0]
>>> layout.set_mask(vec, 0b101)
>>> layout.mask(vec), layout.decode(layout.encode(vec)) == vec
(5, True)
"""

from __future__ import annotations

import struct
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

from protocol.automaton import Automaton
from protocol.network import Environment, Network, NetworkError, Startup
from protocol.topology import End, Link, Port, Topology

__all__ = ["NO_BUDGETS", "Layout", "StateLimitError", "Wired", "Wiring", "potential_links"]

NO_BUDGETS = (0, 0, 0, 0)
"""The budgets of a state whose environment can do nothing (no budget slots)."""


class StateLimitError(ValueError):
    """A table outgrew the packed width (pass ``wide=True``), or a model is misdescribed."""


def potential_links(topology: Topology, environment: Environment) -> tuple[Link, ...]:
    """The topology's links, then the attachable links not among them (each once).

    A link present at the start may also be attachable: once detached, it can close again.
    Raises `protocol.network.NetworkError` for a detachable link that is neither, or a link
    naming a module beyond the topology.
    """
    links = list(topology.links) + [
        lk for lk in dict.fromkeys(environment.attach) if lk not in topology.links
    ]
    for lk in environment.detach:
        if lk not in links:
            raise NetworkError(f"link {lk} can be detached but is neither present nor attachable")
    for lk in links:
        for end in lk.ends:
            if end.module >= topology.modules:
                raise NetworkError(f"link {lk} names module {end.module} beyond the topology")
    return tuple(links)


@dataclass(frozen=True, eq=False)
class Wiring:
    """The channels of a system and where they lead (see the module docstring).

    Attributes
    ----------
    links
        The potential links, indexed as in the link mask.
    initial
        The indices of the links present at the start (the topology's).
    src, dst
        For each directed channel, the end that sends into it and the end it delivers to.
    out
        For each ``(module, int(port))`` with a potential link, its ``(link, channel)`` pairs:
        the channels a send on that port may go into (the one whose link is present).
    attachable, detachable
        Indices of the links the environment may attach or detach.
    static
        True when links never change (no topology-change budget, or nothing to change): then
        every end sends into one fixed channel or nowhere (`routes`).
    routes
        For each ``(module, int(port))`` whose link is present at the start, its channel.
    """

    links: tuple[Link, ...]
    initial: frozenset[int]
    src: tuple[End, ...]
    dst: tuple[End, ...]
    out: Mapping[tuple[int, int], tuple[tuple[int, int], ...]]
    attachable: tuple[int, ...]
    detachable: tuple[int, ...]
    static: bool
    routes: Mapping[tuple[int, int], int] = field(repr=False)

    @classmethod
    def of(cls, topology: Topology, environment: Environment) -> Wiring:
        """The wiring of ``topology`` under what ``environment`` may attach and detach."""
        links = potential_links(topology, environment)
        src = tuple(lk.a if d == 0 else lk.b for lk in links for d in (0, 1))
        dst = tuple(lk.b if d == 0 else lk.a for lk in links for d in (0, 1))
        out: dict[tuple[int, int], list[tuple[int, int]]] = {}
        for ch, end in enumerate(src):
            out.setdefault((end.module, int(end.port)), []).append((ch // 2, ch))
        initial = frozenset(i for i, lk in enumerate(links) if lk in topology.links)
        routes = {key: ch for key, chans in out.items() for lk, ch in chans if lk in initial}
        return cls(
            links=links,
            initial=initial,
            src=src,
            dst=dst,
            out={key: tuple(chans) for key, chans in out.items()},
            attachable=tuple(links.index(lk) for lk in environment.attach),
            detachable=tuple(links.index(lk) for lk in environment.detach),
            static=not (environment.changes and (environment.attach or environment.detach)),
            routes=routes,
        )

    @property
    def channels(self) -> int:
        """How many directed channels (two per potential link)."""
        return len(self.src)

    @property
    def initial_mask(self) -> int:
        """The link mask of the start: a bit for each link of the topology."""
        return sum(1 << i for i in self.initial)

    def channel_ends(self, ch: int) -> tuple[End, End]:
        """The sending and receiving end of directed channel ``ch``."""
        return self.src[ch], self.dst[ch]

    def channels_from(self, module: int, ports: Iterable[Port] | None = None) -> tuple[int, ...]:
        """The channels ``module`` may send into, out of ``ports`` (``None``: every port)."""
        wanted = None if ports is None else {int(p) for p in ports}
        return tuple(
            ch
            for (m, port), chans in self.out.items()
            if m == module and (wanted is None or port in wanted)
            for _, ch in chans
        )

    def present(self, mask: int, module: int, port: Port) -> bool:
        """Whether ``module.port`` carries a link present in link mask ``mask``."""
        return any(mask >> lk & 1 for lk, _ in self.out.get((module, int(port)), ()))


@dataclass(frozen=True, eq=False)
class Layout:
    """Where each part of a global state sits in its vector, and the packed width.

    Attributes
    ----------
    modules, channels
        Slots ``0 .. modules-1`` are modules, the next ``channels`` are channels.
    mask_slot, mask_words, word
        The link mask takes ``mask_words`` slots of ``word`` bits from ``mask_slot``.
    budget_slot, budget_count
        The environment's budgets take ``budget_count`` slots (4, or 0 when it can do
        nothing) from ``budget_slot``.
    world_slot, world_count
        The world slots (``world_count`` of them) start at ``world_slot``.
    sensor
        The slot (absolute) of the world value every module senses on each tick, or None.
    slots
        The length of a state vector.
    """

    modules: int
    channels: int
    word: int
    mask_slot: int
    mask_words: int
    budget_slot: int
    budget_count: int
    world_slot: int
    world_count: int
    sensor: int | None
    slots: int
    packing: struct.Struct = field(repr=False)

    @classmethod
    def of(
        cls,
        wiring: Wiring,
        *,
        modules: int,
        budgets: bool,
        world: int = 0,
        sensor: int | None = None,
        wide: bool = False,
    ) -> Layout:
        """The layout of ``modules`` modules on ``wiring``, with budget slots if ``budgets``,
        ``world`` world slots of which number ``sensor`` (relative) is sensed, packed in 32
        bits a slot if ``wide`` (else 16)."""
        if sensor is not None and not 0 <= sensor < world:
            raise NetworkError(f"sensor slot {sensor} is not one of {world} world slots")
        word = 32 if wide else 16
        mask_slot = modules + wiring.channels
        mask_words = max(1, -(-len(wiring.links) // word))
        budget_slot = mask_slot + mask_words
        world_slot = budget_slot + (4 if budgets else 0)
        slots = world_slot + world
        return cls(
            modules=modules,
            channels=wiring.channels,
            word=word,
            mask_slot=mask_slot,
            mask_words=mask_words,
            budget_slot=budget_slot,
            budget_count=4 if budgets else 0,
            world_slot=world_slot,
            world_count=world,
            sensor=None if sensor is None else world_slot + sensor,
            slots=slots,
            packing=struct.Struct(f"<{slots}{'I' if wide else 'H'}"),
        )

    # -- packing ----------------------------------------------------------------------------
    def encode(self, vec: Sequence[int]) -> bytes:
        """The packed key of a state vector (`StateLimitError` if a value is too wide)."""
        try:
            return self.packing.pack(*vec)
        except struct.error:
            raise StateLimitError(
                f"more than {2**self.word - 1} distinct values in one table: use wide=True"
            ) from None

    def decode(self, key: bytes) -> list[int]:
        """The state vector of a packed key."""
        return list(self.packing.unpack(key))

    # -- regions ----------------------------------------------------------------------------
    def channel_slot(self, ch: int) -> int:
        """The slot of directed channel ``ch``."""
        return self.modules + ch

    def mask(self, vec: Sequence[int]) -> int:
        """The link mask of ``vec``: bit ``l`` set when potential link ``l`` is present."""
        words = vec[self.mask_slot : self.budget_slot]
        return sum(w << (self.word * i) for i, w in enumerate(words))

    def set_mask(self, vec: list[int], mask: int) -> None:
        """Write link mask ``mask`` into ``vec`` (in place)."""
        full = (1 << self.word) - 1
        for i in range(self.mask_words):
            vec[self.mask_slot + i] = (mask >> (self.word * i)) & full

    def budgets(self, vec: Sequence[int]) -> tuple[int, ...]:
        """The remaining budgets (changes, crashes, senses, commands): all 0 without slots."""
        if not self.budget_count:
            return NO_BUDGETS
        return tuple(vec[self.budget_slot : self.budget_slot + self.budget_count])

    def world(self, vec: Sequence[int]) -> tuple[int, ...]:
        """The world slots of ``vec``."""
        return tuple(vec[self.world_slot : self.slots])

    def sensed(self, vec: Sequence[int]) -> int | None:
        """The reading every module senses on a tick in ``vec`` (an index), or None."""
        return None if self.sensor is None else vec[self.sensor]


class Wired(Protocol):
    """What every `protocol.system.System` offers to the modules that read its states."""

    @property
    def n(self) -> int:
        """How many modules."""

    @property
    def channels(self) -> int:
        """How many directed channels."""

    @property
    def automaton(self) -> Automaton[Any]:
        """The program every module runs."""

    @property
    def network(self) -> Network:
        """Channel semantics and time model."""

    @property
    def environment(self) -> Environment:
        """What the world may do."""

    @property
    def startup(self) -> Startup:
        """Whether modules start together or when the scheduler chooses."""

    @property
    def ticks(self) -> bool:
        """Whether modules have clocks."""

    @property
    def wiring(self) -> Wiring:
        """Channels and routes."""

    @property
    def layout(self) -> Layout:
        """The slots of a state vector."""
