"""Loop detection (section 3 of the paper): models, properties, and ``rolltrack check loop|ac``.

Three kinds of model, all `protocol.system.System` objects the checker, Hypothesis and the
Markov analysis drive alike:

- `hormone_system`: the NOTALOOP hormone (`protocol.hormone`) with connection types given by
  an *oracle* (`OracleSystem`): exact types at start and at once after every topology change,
  as if AC had settled instantly. Fast; checks the hormone's own rules.
- `ac_system`: Adaptive Communication (`protocol.ac`) alone, probes on all six ports.
- `stack_system`: the composition ``Stack([AC, hormone])``, types learnt from probes.

Topology changes come from `loop_environment`: a chain may close into a cycle (its two free
end ports joined) and a cycle may open (any of its links removed), up to ``changes`` times.

Properties (evaluated against `protocol.groundtruth`):

- *no false loop* (always): no module that is off every rolling-track loop holds
  ``isInLoop = true``;
- *isInLoop matches the loops* (stabilises): after the last topology change every module's
  ``isInLoop`` equals whether it lies on a rolling-track loop, from some point on for ever;
- *isInLoop matches the FRONT/BACK cycles* (stabilises): the same against every FRONT/BACK
  cycle, oriented or not (what the protocol computes on mis-oriented cycles);
- *AC types match* (stabilises): the ports AC reports connected are the linked ones.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from protocol.ac import ACState, AdaptiveCommunication
from protocol.automaton import Automaton, Send, Stack, Update
from protocol.checker.model import Action, Branches, Key, Successors
from protocol.checker.por import Vocabulary, system_vocabulary
from protocol.checker.properties import Property, Reads, always, sometimes, stabilises
from protocol.groundtruth import (
    ConnectionType,
    connection_type,
    fb_components,
    loop_membership,
)
from protocol.hormone import Hormone, HormoneState, NotALoop
from protocol.network import Environment, Network
from protocol.system import System
from protocol.topology import FB_PORTS, End, Link, Port, Topology
from protocol.view import View

__all__ = [
    "AC_KINDS",
    "AC_TYPES",
    "CYCLE_TRUTH",
    "LOOP_TRUTH",
    "NO_FALSE_LOOP",
    "OracleSystem",
    "Truth",
    "ac_ports",
    "ac_properties",
    "ac_system",
    "chain",
    "flags",
    "hormone_system",
    "in_flight_hormones",
    "loop_environment",
    "loop_properties",
    "matches_cycles",
    "matches_loops",
    "no_false_loop",
    "oriented_type",
    "ring",
    "stack_system",
    "truth_of",
]

NO_FALSE_LOOP = "no false loop"
LOOP_TRUTH = "isInLoop matches the loops"
CYCLE_TRUTH = "isInLoop matches the FRONT/BACK cycles"
AC_TYPES = "AC ports match the links"
AC_KINDS = "AC connection types match"


# -- ground truth, memoised per topology ---------------------------------------------------------
@dataclass(frozen=True)
class Truth:
    """What the properties compare against, for one topology."""

    in_loop: tuple[bool, ...]  # on a rolling-track loop (every link BACK -> FRONT)
    on_cycle: tuple[bool, ...]  # on any FRONT/BACK cycle, oriented or not
    types: tuple[ConnectionType, ...]
    oriented_types: tuple[ConnectionType, ...]  # counting only FRONT-BACK links
    ports: tuple[frozenset[Port], ...]


_TRUTHS: OrderedDict[Topology, Truth] = OrderedDict()
"""Ground truths by topology value, the most recent `TRUTH_CACHE` kept."""
TRUTH_CACHE = 4096
_LAST: list[Any] = [None, None]
"""The last topology asked and its truth: a system's views mostly share one object."""


def truth_of(topology: Topology) -> Truth:
    """The ground truth of ``topology`` (memoised by value; topologies are immutable)."""
    if _LAST[0] is topology:
        truth: Truth = _LAST[1]
        return truth
    found = _TRUTHS.get(topology)
    if found is None:
        n = range(topology.modules)
        cycles = {m for c in fb_components(topology) if c.cycle for m in c.modules}
        found = Truth(
            loop_membership(topology),
            tuple(m in cycles for m in n),
            tuple(connection_type(topology, m) for m in n),
            tuple(oriented_type(topology, m) for m in n),
            tuple(topology.connected_ports(m) for m in n),
        )
        _TRUTHS[topology] = found
        if len(_TRUTHS) > TRUTH_CACHE:
            _TRUTHS.popitem(last=False)
    _LAST[:] = [topology, found]
    return found


def oriented_type(topology: Topology, module: int) -> ConnectionType:
    """The connection type counting FRONT only when it meets a BACK, and BACK a FRONT.

    >>> t = Topology.parse("0.B-1.F 1.B-2.B")
    >>> [str(oriented_type(t, m)) for m in range(3)]
    ['BK', 'FT', 'none']
    """

    def meets(port: Port, other: Port) -> bool:
        end = topology.neighbour(module, port)
        return end is not None and end.port is other

    return ConnectionType.of(front=meets(Port.FRONT, Port.BACK), back=meets(Port.BACK, Port.FRONT))


def ring(n: int) -> Topology:
    """The rolling-track ring ``i.B-(i+1).F`` (multi-link, so that n = 2 works)."""
    return Topology(n, (_forward_link(i, (i + 1) % n) for i in range(n)), multi=True)


def chain(n: int) -> Topology:
    """The open chain ``i.B-(i+1).F`` (a ring of n with its last link missing)."""
    return Topology(n, (_forward_link(i, i + 1) for i in range(n - 1)), multi=True)


def _forward_link(a: int, b: int) -> Link:
    return Link(End(a, Port.BACK), End(b, Port.FRONT))


# -- the oracle ------------------------------------------------------------------------------------
class OracleSystem(System):
    """A `System` whose modules are told their true connection type, at once.

    At start and right after every attach or detach, each module at an end of the changed link
    receives ``Update(layer, connection_type)``: Adaptive Communication with no lag. With
    ``oriented`` the type counts only FRONT-BACK links (`oriented_type`, a proposed fix). The
    automaton's `Update` step must be certain and send nothing. Everything else (keys,
    symmetry, traces, charts) is the plain `System`'s.
    """

    def __init__(
        self,
        topology: Topology,
        automaton: Automaton[Any],
        *,
        oriented: bool = False,
        layer: str = "oracle",
        **kwargs: Any,
    ) -> None:
        self.layer, self.oriented = layer, oriented
        super().__init__(topology, automaton, **kwargs)
        self._informed: dict[tuple[int, ConnectionType], int] = {}

    def initial(self) -> Branches:
        return [(p, self._inform(k, range(self.n))) for p, k in super().initial()]

    def successors(self, key: Key) -> Successors:
        out: list[tuple[Action, Branches]] = []
        for action, branches in super().successors(key):
            if action.kind in ("attach", "detach", "restart"):
                modules = self._touched(action)
                out.append((action, [(p, self._inform(k, modules)) for p, k in branches]))
            else:
                out.append((action, branches))
        return out

    def por_vocabulary(self) -> Vocabulary:
        """`System`'s: the oracle speaks only on attach, detach (which touch everything) and
        restart (whose footprint reads the links)."""
        return system_vocabulary(self)

    def _touched(self, action: Action) -> tuple[int, ...]:
        if action.kind == "restart":
            return (action.a,)
        link = self.links[action.a]
        return (link.a.module, link.b.module)

    def _inform(self, key: Key, modules: Iterable[int]) -> Key:
        if not isinstance(key, bytes):
            return key
        vec = self.decode(key)
        view = View(self, vec)
        truth = truth_of(view.topology)
        types = truth.oriented_types if self.oriented else truth.types
        for m in modules:
            if view.running(m):
                vec[m] = self._update(vec[m], types[m])
        return self.encode(vec)

    def _update(self, sid: int, kind: ConnectionType) -> int:
        found = self._informed.get((sid, kind))
        if found is None:
            outcomes = self.automaton.step(self.states.values[sid], Update(self.layer, kind))
            if len(outcomes) != 1 or any(isinstance(e, Send) for e in outcomes[0].effects):
                raise ValueError("an oracle Update must have one outcome and send nothing")
            found = self._informed[(sid, kind)] = self.states.id(outcomes[0].state)
        return found


# -- environments and systems ---------------------------------------------------------------------
def loop_environment(topology: Topology, changes: int, *, anywhere: bool = False) -> Environment:
    """Close chains into cycles and open cycles into chains, ``changes`` times in all.

    A FRONT/BACK chain of two or more modules may gain the link joining its two free end ports
    (and lose it again); a cycle may lose any of its links (a `System` cannot attach a link
    that is present at the start, so an opened cycle stays open).
    """
    attach: list[Link] = []
    detach: list[Link] = []
    for comp in fb_components(topology):
        if comp.cycle:
            detach += comp.links
        elif len(comp.modules) >= 2:
            closing = _closing_link(topology, comp.modules[0], comp.modules[-1])
            if closing is not None:
                attach.append(closing)
                detach += (*comp.links, closing) if anywhere else (closing,)
    if not changes or not (attach or detach):
        return Environment()
    return Environment(attach=tuple(attach), detach=tuple(detach), changes=changes)


def _closing_link(topology: Topology, first: int, last: int) -> Link | None:
    def free(m: int) -> Port | None:
        return next((p for p in FB_PORTS if topology.link_at(m, p) is None), None)

    a, b = free(last), free(first)
    if a is None or b is None:
        return None
    link = Link(End(last, a), End(first, b))
    return None if link in topology.links else link


def _multi(topology: Topology) -> Topology:
    return Topology(topology.modules, topology.links, multi=True)


def _network(delay: int, capacity: int | None, lossy: bool = False) -> Network:
    return Network(deadline=delay, capacity=capacity, lossy=lossy)


def hormone_system(
    topology: Topology,
    hormone: Hormone,
    *,
    delay: int,
    changes: int = 0,
    capacity: int | None = None,
    oriented: bool = False,
    lossy: bool = False,
    environment: Environment | None = None,
) -> OracleSystem:
    """The hormone on ``topology`` with oracle connection types, delivery deadline ``delay``."""
    topology = _multi(topology)
    env = environment if environment is not None else loop_environment(topology, changes)
    return OracleSystem(
        topology,
        hormone,
        oriented=oriented,
        network=_network(delay, capacity, lossy),
        environment=env,
    )


def ac_system(
    topology: Topology,
    ac: AdaptiveCommunication,
    *,
    delay: int,
    detach: Sequence[Link] | None = None,
    changes: int = 0,
) -> System:
    """AC alone; the environment may remove ``detach`` links (default: any), ``changes`` times."""
    topology = _multi(topology)
    links = tuple(topology.links if detach is None else detach)
    env = Environment(detach=links, changes=changes) if changes and links else Environment()
    return System(topology, ac, network=_network(delay, None), environment=env)


def stack_system(
    topology: Topology,
    ac: AdaptiveCommunication,
    hormone: Hormone,
    *,
    delay: int,
    changes: int = 0,
    capacity: int | None = None,
) -> System:
    """``Stack([AC, hormone])``: connection types learnt from probes, not from an oracle."""
    topology = _multi(topology)
    env = loop_environment(topology, changes)
    stack = Stack([ac, hormone])
    return System(topology, stack, network=_network(delay, capacity), environment=env)


# -- properties ------------------------------------------------------------------------------------
def _hormone_state(state: Any) -> HormoneState | None:
    if isinstance(state, HormoneState):
        return state
    if isinstance(state, tuple):
        return next((s for s in state if isinstance(s, HormoneState)), None)
    return None


def _ac_state(state: Any) -> ACState | None:
    if isinstance(state, ACState):
        return state
    if isinstance(state, tuple):
        return next((s for s in state if isinstance(s, ACState)), None)
    return None


def flags(view: View) -> tuple[bool, ...]:
    """Every module's ``isInLoop`` (False for a module not running)."""
    out = []
    for state in view.modules:
        h = _hormone_state(state)
        out.append(h is not None and h.is_in_loop)
    return tuple(out)


def no_false_loop(view: View) -> bool:
    """No module off every rolling-track loop holds ``isInLoop = true``."""
    truth = truth_of(view.topology).in_loop
    return all(t or not f for f, t in zip(flags(view), truth, strict=True))


def matches_loops(view: View) -> bool:
    """Every module's ``isInLoop`` equals whether it lies on a rolling-track loop."""
    return flags(view) == truth_of(view.topology).in_loop


def matches_cycles(view: View) -> bool:
    """Every module's ``isInLoop`` equals whether it lies on a FRONT/BACK cycle."""
    return flags(view) == truth_of(view.topology).on_cycle


def _someone_in_loop(view: View) -> bool:
    return any(flags(view))


def _flag(state: Any) -> bool:
    """What `flags` reads of one module: its ``isInLoop``."""
    h = _hormone_state(state)
    return h is not None and h.is_in_loop


FLAG_READS = Reads(modules=_flag, topology=True)
"""What the loop properties read: each module's ``isInLoop`` and the links present."""


def loop_properties(*, cycles: bool = True) -> list[Property]:
    """The loop-detection properties (names in this module's constants)."""
    props = [
        always(
            NO_FALSE_LOOP,
            no_false_loop,
            "no module off every rolling-track loop holds isInLoop = true",
            reads=FLAG_READS,
        ),
        stabilises(
            LOOP_TRUTH,
            matches_loops,
            "after the last change, isInLoop equals rolling-loop membership, for ever",
        ),
        sometimes(
            "a module declares a loop",
            _someone_in_loop,
            "non-vacuity",
            reads=Reads(modules=_flag),
        ),
    ]
    if cycles:
        props.insert(
            2,
            stabilises(
                CYCLE_TRUTH,
                matches_cycles,
                "after the last change, isInLoop equals FRONT/BACK-cycle membership, for ever",
            ),
        )
    return props


def ac_ports(ac: AdaptiveCommunication) -> Callable[[View], tuple[frozenset[Port] | None, ...]]:
    """The ports each module's AC reports connected (None for a module not running)."""

    def read(view: View) -> tuple[frozenset[Port] | None, ...]:
        states = [_ac_state(s) for s in view.modules]
        return tuple(None if s is None else ac.connected_ports(s) for s in states)

    return read


def ac_properties(ac: AdaptiveCommunication) -> list[Property]:
    """AC's properties: the ports it reports connected are the linked ones, and its connection
    types the true ones (counting only FRONT-BACK links when oriented), from some point on."""
    read = ac_ports(ac)

    def ports(view: View) -> bool:
        return read(view) == truth_of(view.topology).ports

    def kinds(view: View) -> bool:
        truth = truth_of(view.topology)
        want = truth.oriented_types if ac.oriented else truth.types
        states = [_ac_state(s) for s in view.modules]
        return all(
            s is not None and ac.connection_type(s) is k for s, k in zip(states, want, strict=True)
        )

    return [
        stabilises(AC_TYPES, ports, "after the last change, AC's ports are the links"),
        stabilises(AC_KINDS, kinds, "after the last change, AC's connection types are right"),
    ]


def in_flight_hormones(view: View) -> int:
    """How many NOTALOOP hormones are in flight (alone or tagged by a `Stack`)."""
    return sum(1 for _, _, m in view.in_flight() if isinstance(getattr(m, "msg", m), NotALoop))
