"""Modules running one automaton over a network and an environment: a checkable `Model`.

The state of the whole system is a vector of small integers, compressed the way SPIN's
COLLAPSE mode does it: every module's local state, every channel's contents and every message
is interned once in a table, and a global state stores only their indices (plus a bitmask of
present links and the environment's remaining budgets), packed into a ``bytes`` key. Steps
of the automaton and channel operations are memoised on those indices, so exploring a state
space costs dictionary look-ups, not protocol code, once each local situation has been seen.

Slots of the vector (`protocol.wiring.Layout`)::

    [module 0 .. n-1 | channel 0 .. 2L-1 | link-mask words | budgets (only if any) | world]

The *world* slots (none unless ``world`` is given) hold global values that no module owns,
such as the orientation of the whole loop; a subclass gives them meaning (see
`specs.world.WorldSystem`). With ``sensor`` set, one of them names the reading every module
senses at each of its ticks: the tick is ``Sense(reading)`` then ``Tick``, as a module's
control loop samples its accelerometer.

Potential link ``l`` (the topology's links, then the environment's attachable ones) has two
directed channels: ``2l`` carries messages from ``link.a`` to ``link.b``, ``2l + 1`` back
(`protocol.wiring.Wiring`).

`System` is put together from modules named after what they hold: `protocol.wiring` (channels,
routes, the state layout), `protocol.interning` (interned tables, memoised local steps),
`protocol.transitions` (the successors of a state vector), `protocol.stepwise` (one action
at a time, next keys only), `protocol.view` (what properties see) and `protocol.narration`
(descriptions and effects for traces). What a subclass or a tool may use is public:

==========================  ================================================================
``wiring``, ``layout``      `Wiring` and `Layout`: links, channel ends, routes, slots
``steps``                   `LocalSteps`: the interned tables (``states``, ``messages``,
                            ``contents``, also on the system) and memoised local steps
``tell``, ``start_afresh``  one module's step from outside (an oracle, a reboot)
``actions``, ``next``       one action at a time (``plain_actions``, ``plain_next`` on vectors)
``next_keys``               next keys only (``keys_by_action`` on vectors)
``por_vocabulary``          footprints for partial-order reduction
==========================  ================================================================
"""

from __future__ import annotations

import random
from collections.abc import Hashable, Sequence
from typing import Any

from protocol import narration
from protocol.automaton import Automaton, Effect
from protocol.checker.footprints import Vocabulary, system_vocabulary
from protocol.checker.model import Action, Key
from protocol.interning import LocalSteps
from protocol.network import Environment, Network, NetworkError, Order, Startup
from protocol.slots import CRASHED, NOT_STARTED
from protocol.stepwise import Stepwise
from protocol.topology import End, Port, Topology
from protocol.view import View
from protocol.wiring import Layout, StateLimitError, Wiring

__all__ = ["CRASHED", "NOT_STARTED", "StateLimitError", "System", "View"]

_ENV_KINDS = frozenset({"attach", "detach", "crash", "restart", "sense", "command"})


class System(Stepwise):
    """``topology.modules`` anonymous modules, each running ``automaton``, over ``network``.

    Parameters
    ----------
    topology
        The initial configuration.
    automaton
        The program every module runs (one object: modules are anonymous).
    network
        Channel semantics and time model.
    environment
        What the world may do, with budgets.
    startup
        All modules start together at time 0 (default), or each when the scheduler chooses (a
        message to a module that has not started starts it first).
    ticks
        Whether modules have clocks at all; protocols without timers run faster without them.
    wide
        Pack state indices in 32 bits instead of 16 (for more than 65,535 distinct values).
    initial
        Explicit initial local states, one tuple per initial configuration (each already
        started: no `Start` event follows). Use it for a designated initiator, which breaks
        anonymity on purpose; symmetry reduction then keeps only the permutations that map
        the initial configurations onto themselves.
    world
        Initial values of the world slots (global, unowned; permutations leave them alone).
    sensor
        Index of the world slot that holds the index, in ``environment.readings``, of the
        reading every module senses on each tick (``None``: ticks sense nothing).
    """

    def __init__(
        self,
        topology: Topology,
        automaton: Automaton[Any],
        *,
        network: Network | None = None,
        environment: Environment | None = None,
        startup: Startup = Startup.TOGETHER,
        ticks: bool = True,
        wide: bool = False,
        initial: Sequence[Sequence[Hashable]] | None = None,
        world: Sequence[int] = (),
        sensor: int | None = None,
    ) -> None:
        self.topology, self.automaton = topology, automaton
        self.network = network or Network()
        self.environment = env = environment or Environment()
        self.startup, self.ticks, self.n = startup, ticks, topology.modules
        self.wiring = wiring = Wiring.of(topology, env)
        """Links, channel ends and routes (`protocol.wiring.Wiring`)."""
        self.links = wiring.links
        self.channels = wiring.channels
        for m in env.crash:
            if not 0 <= m < self.n:
                raise NetworkError(f"module {m} may crash but the topology has {self.n} modules")
        self.world_initial = tuple(world)
        self.layout = layout = Layout.of(
            wiring,
            modules=self.n,
            budgets=not env.quiet,
            world=len(self.world_initial),
            sensor=sensor,
            wide=wide,
        )
        """The slots of a state vector (`protocol.wiring.Layout`)."""
        if sensor is not None and not env.readings:
            raise NetworkError("a sensed tick needs environment readings to sense")
        self.world_slot = layout.world_slot
        """The first world slot (``slots`` when there are none)."""
        self.slots = layout.slots
        self.steps = steps = LocalSteps(automaton, self.network, env)
        """The interned tables and memoised local steps (`protocol.interning.LocalSteps`)."""
        self.states, self.messages, self.contents = steps.states, steps.messages, steps.contents
        self.sampler: random.Random | None = None
        """When set, a step with several outcomes yields one, drawn with this generator, and
        the branch carries its probability: for random walks (`protocol.checker.simulate`)
        on models whose global ticks would multiply out every module's draws."""
        self.explicit_initial = None if initial is None else tuple(tuple(c) for c in initial)
        for config in self.explicit_initial or ():
            if len(config) != self.n:
                raise NetworkError(
                    f"an initial configuration needs {self.n} module states, got {len(config)}"
                )
        self._topologies: dict[tuple[int, ...], Topology] = {}
        # Private aliases for the hot paths of `Transitions` and `Stepwise`.
        self._dst, self._out, self._static = wiring.dst, dict(wiring.out), wiring.static
        self._route = {key: self.n + ch for key, ch in wiring.routes.items()}
        self._sensor, self._initial_id = layout.sensor, steps.initial_id
        self._tick_action = [Action("tick", m) for m in range(self.n)]
        self._deliver_action = [Action("deliver", ch, 0) for ch in range(self.channels)]
        self._pack, self._unpack = layout.packing.pack, layout.packing.unpack
        self._step_memo, self._step = steps.step_memo, steps.step
        self._pop_memo, self._pop = steps.pop_memo, steps.pop
        self._push_memo, self._push_one = steps.push_memo, steps.push
        self._age = steps.aged

    # -- for the checker ----------------------------------------------------------------------
    def por_vocabulary(self) -> Vocabulary:
        """Every transition with its footprint, for partial-order reduction
        (`protocol.checker.footprints.system_vocabulary`). A subclass that changes
        `successors` must define its own (the reduction refuses a model that does not)."""
        return system_vocabulary(self)

    def fairness(self, key: Key, action: Action) -> Hashable | None:
        kind = action.kind
        if kind == "deliver":
            if self.network.order is Order.FIFO:
                return ("deliver", action.a)
            vec = self.decode(key)
            entry = self.contents.values[vec[self.n + action.a]][action.b]
            return ("deliver", action.a, entry[0] if self.network.timed else entry)
        if kind in ("tick", "start"):
            return (kind, action.a)
        return None

    def environmental(self, action: Action) -> bool:
        return action.kind in _ENV_KINDS

    def module_label(self, module: int) -> Hashable:
        """What, beyond its links, sets ``module`` apart for symmetry reduction (nothing:
        modules are anonymous). A subclass that treats modules differently (an oracle that
        names one, a fault for one) returns what differs, so that no automorphism maps it
        onto another."""
        return None

    # -- reading states -----------------------------------------------------------------------
    def view(self, key: Key) -> View:
        return View(self, self.decode(key))

    def describe_action(self, key: Key, action: Action) -> str:
        return narration.describe_action(self, key, action)

    def describe_state(self, key: Key) -> str:
        return narration.describe_state(self, key)

    def explain(self, key: Key, action: Action, next_key: Key) -> list[tuple[int, Effect]]:
        """The effects each module produced in this step (see `protocol.narration.explain`)."""
        return narration.explain(self, key, action, next_key)

    def linked(self, key: Key, module: int, port: Port) -> bool:
        """Whether ``module.port`` carries a present link in state ``key``."""
        return self.wiring.present(self.layout.mask(self.decode(key)), module, port)

    def topology_of(self, mask: int) -> Topology:
        """The topology of the links present in ``mask`` (memoised)."""
        bits = tuple(i for i in range(len(self.links)) if mask >> i & 1)
        found = self._topologies.get(bits)
        if found is None:
            found = Topology(self.n, (self.links[i] for i in bits), multi=self.topology.multi)
            self._topologies[bits] = found
        return found

    def channel_ends(self, ch: int) -> tuple[End, End]:
        """The sending and receiving end of directed channel ``ch``."""
        return self.wiring.channel_ends(ch)
