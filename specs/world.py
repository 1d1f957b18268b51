"""The checker's model of the world the module program lives in: the loop's pose, and oracles.

`WorldSystem` is a `protocol.system.System` with two additions, both outside the modules:

- **The pose of the loop**, one global value (`protocol.orientation.Orientation`) in a world
  slot. Every module senses it on each of its ticks (``Sense(pose)`` then ``Tick``, as a
  control loop samples its accelerometer), so after a change each module notices it within
  one tick of its own clock. The environment may change it, each kind of change within a
  budget: the loop *falls* on either side (from upright or tipping), and *tips* over (the
  rolling cycle: upright, tipping, upright), landing again by itself. The loop *stands up* by
  itself when the modules have done enough of the recovery sequence: ``stands(view)`` is
  checked after every step, and a fallen loop for which it holds is upright from then on.
  That is the physics the protocols cannot see, reduced to what they react to.
- **Oracles**: at start, after each topology change and after a restart, every running
  module hears ``Update(layer, value)`` for each `Oracle`, a function of the topology (the
  true connection types, the loop's size, whether the module leads it). With them a layer
  verified on its own can be left out of a composed model (`protocol.controller.Source`).

Examples
--------
>>> from protocol.controller import ControllerConfig, Source, program
>>> from specs.toys import ring
>>> config = ControllerConfig(modules=2, delay=1, types=Source.ORACLE, sizes=Source.ORACLE,
...                           leaders=Source.ORACLE)
>>> system = WorldSystem(ring(2), program(config), oracles=controller_oracles(config),
...                      world=World(falls=1))
>>> system.pose(system.initial()[0][1])
<Orientation.UPRIGHT: 'upright'>
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Iterable, Sequence
from dataclasses import dataclass, replace
from fractions import Fraction
from typing import Any

from protocol.checker.footprints import Vocabulary, everything, send_tokens, system_vocabulary
from protocol.checker.model import OVERFLOW, Action, ActionKind, Branches, Key, Successors
from protocol.controller import LEADER_ORACLE, SIZE_ORACLE, TYPE_ORACLE, ControllerConfig
from protocol.controller import Source as LayerSource
from protocol.election import Status
from protocol.groundtruth import rolling_loops
from protocol.network import Environment
from protocol.orientation import Orientation, Side
from protocol.system import System
from protocol.topology import Topology
from protocol.view import View
from specs.loop import truth_of

__all__ = [
    "ORIENTATIONS",
    "Oracle",
    "World",
    "WorldSystem",
    "controller_oracles",
    "leader_oracle",
    "size_oracle",
    "type_oracle",
]

ORIENTATIONS: tuple[Orientation, ...] = tuple(Orientation)
"""The environment's readings: the world slot holds an index into this tuple."""

_POSE, _FALLS, _TIPS, _LOSSES, _DUPLICATES, _REBOOTS = range(6)
_ONE = Fraction(1)
_WORLD_KINDS = frozenset({"fall", "tip", "lose", "duplicate", "reboot"})


@dataclass(frozen=True)
class World:
    """The pose of the loop and what the environment may do to it.

    Attributes
    ----------
    start
        The pose at power-up.
    falls
        How many times the loop may fall flat (on any side in ``sides``).
    sides
        The sides it may fall on.
    tips
        How many times the environment may tip the loop over (the rolling cycle); a tipping
        loop lands again by itself, a weakly fair action, unless it falls flat first.
    losses, duplicates
        How many messages the environment may lose (the oldest of a channel) or duplicate
        (a copy of the oldest joins the end of its channel, to arrive after newer ones).
        Bounded, unlike a lossy `protocol.network.Network`, so that a liveness property
        means "after finitely many faults".
    reboot, reboots
        Modules that may reboot (lose their state and start afresh in one step, messages
        to them still in flight), and how many reboots in all.
    """

    start: Orientation = Orientation.UPRIGHT
    falls: int = 0
    sides: tuple[Side, ...] = (Side.LEFT, Side.RIGHT)
    tips: int = 0
    losses: int = 0
    duplicates: int = 0
    reboot: tuple[int, ...] = ()
    reboots: int = 0

    @property
    def slots(self) -> tuple[int, ...]:
        """The initial world slots: the pose, then every budget."""
        w = self
        pose = ORIENTATIONS.index(w.start)
        return (pose, w.falls, w.tips, w.losses, w.duplicates, w.reboots if w.reboot else 0)


@dataclass(frozen=True)
class Oracle:
    """``Update(layer, value(topology, module))`` told to every running module.

    ``anonymous``: the value depends only on the topology around the module, never on its
    number, so every automorphism of the topology preserves it (symmetry reduction stays
    sound). An oracle that names a module (a designated leader) is not anonymous.
    """

    layer: str
    value: Callable[[Topology, int], Hashable]
    anonymous: bool = True


def type_oracle(*, oriented: bool = True) -> Oracle:
    """The true connection type (counting only FRONT-BACK links when ``oriented``)."""

    def value(topology: Topology, module: int) -> Hashable:
        truth = truth_of(topology)
        return (truth.oriented_types if oriented else truth.types)[module]

    return Oracle(TYPE_ORACLE, value)


def _loop_of(topology: Topology, module: int) -> tuple[int, ...] | None:
    for loop in rolling_loops(topology):
        if module in loop.modules:
            return tuple(loop.modules)
    return None


def size_oracle() -> Oracle:
    """The size of the rolling loop the module lies on (None off every loop)."""

    def value(topology: Topology, module: int) -> Hashable:
        loop = _loop_of(topology, module)
        return None if loop is None else len(loop)

    return Oracle(SIZE_ORACLE, value)


def leader_oracle() -> Oracle:
    """`Status.LEADER` for the lowest-numbered module of each rolling loop, else PASSIVE."""

    def value(topology: Topology, module: int) -> Hashable:
        loop = _loop_of(topology, module)
        if loop is None:
            return Status.IDLE
        return Status.LEADER if module == min(loop) else Status.PASSIVE

    return Oracle(LEADER_ORACLE, value, anonymous=False)


def controller_oracles(config: ControllerConfig) -> tuple[Oracle, ...]:
    """The oracles the layers of ``config`` marked `Source.ORACLE` need."""
    out = []
    if config.types is LayerSource.ORACLE:
        out.append(type_oracle(oriented=config.fixed_detection))
    if config.sizes is LayerSource.ORACLE:
        out.append(size_oracle())
    if config.leaders is LayerSource.ORACLE:
        out.append(leader_oracle())
    return tuple(out)


class WorldSystem(System):
    """A `System` in a world with a pose the modules sense and oracles they hear.

    Parameters
    ----------
    topology, automaton
        As for `System`.
    oracles
        What every running module is told at start, after a topology change and a restart.
    world
        The pose and the environment's budgets for changing it.
    stands
        When a fallen loop is upright again (checked after every step); ``None``: never.
    tell_on_restart
        Tell the oracles to a module that restarts (default); without, it knows nothing.
    fault_window
        Losses, duplicates and reboots are possible only in states where it holds (for
        example "while recovery is under way"), and so are topology changes when
        ``window_changes``; ``None``: always.
    fall_window
        The loop may fall only in states where it holds (for example "while it rolls");
        ``None``: whenever it is not lying flat already.
    **kwargs
        The rest of `System`'s options (network, environment, startup...).
    """

    def __init__(
        self,
        topology: Topology,
        automaton: Any,
        *,
        oracles: Sequence[Oracle] = (),
        world: World | None = None,
        stands: Callable[[View], bool] | None = None,
        environment: Environment | None = None,
        tell_on_restart: bool = True,
        fault_window: Callable[[View], bool] | None = None,
        window_changes: bool = False,
        fall_window: Callable[[View], bool] | None = None,
        **kwargs: Any,
    ) -> None:
        self.fault_window, self.window_changes = fault_window, window_changes
        self.fall_window = fall_window
        self.oracles, self.world, self.stands = tuple(oracles), world or World(), stands
        self.tell_on_restart = tell_on_restart
        env = replace(environment or Environment(), readings=ORIENTATIONS)
        super().__init__(
            topology, automaton, environment=env, world=self.world.slots, sensor=_POSE, **kwargs
        )
        for m in self.world.reboot:
            if not 0 <= m < self.n:
                raise ValueError(f"module {m} may reboot but there are {self.n} modules")
        self._truth: dict[int, tuple[tuple[Hashable, ...], ...]] = {}

    # -- the pose -----------------------------------------------------------------------------
    def pose(self, key: Key) -> Orientation:
        """The loop's pose in state ``key``."""
        return ORIENTATIONS[self.decode(key)[self.world_slot + _POSE]]

    def successors(self, key: Key) -> Successors:
        out: list[tuple[Action, Branches]] = []
        vec = self.decode(key)
        closed = self.window_changes and not self._in_window(vec)
        for action, branches in super().successors(key):
            if closed and action.kind in ("attach", "detach"):
                continue
            if action.kind in ("attach", "detach") or (
                action.kind == "restart" and self.tell_on_restart
            ):
                touched = range(self.n) if action.kind != "restart" else (action.a,)
                out.append((action, self._told(branches, touched)))
            else:
                out.append((action, [(p, self._settle(k)) for p, k in branches]))
        self._world_actions(vec, out)
        self._fault_actions(vec, out)
        return out

    def _in_window(self, vec: list[int]) -> bool:
        return self.fault_window is None or self.fault_window(View(self, vec))

    def initial(self) -> Branches:
        return self._told(super().initial(), range(self.n))

    def _world_actions(self, vec: list[int], out: list[tuple[Action, Branches]]) -> None:
        w = self.world_slot
        pose = ORIENTATIONS[vec[w + _POSE]]
        may_fall = self.fall_window is None or self.fall_window(View(self, vec))
        if vec[w + _FALLS] and not pose.fallen and may_fall:
            for side in self.world.sides:
                moved = vec.copy()
                moved[w + _POSE] = ORIENTATIONS.index(Orientation.fallen_on(side))
                moved[w + _FALLS] -= 1
                action = Action("fall", list(Side).index(side))
                out.append((action, [(_ONE, self._settle(self.encode(moved)))]))
        if pose is Orientation.UPRIGHT and vec[w + _TIPS]:
            moved = vec.copy()
            moved[w + _POSE] = ORIENTATIONS.index(Orientation.TIPPING)
            moved[w + _TIPS] -= 1
            out.append((Action("tip"), [(_ONE, self.encode(moved))]))
        if pose is Orientation.TIPPING:  # a tipping loop lands (fairly: it cannot hang)
            moved = vec.copy()
            moved[w + _POSE] = ORIENTATIONS.index(Orientation.UPRIGHT)
            out.append((Action("land"), [(_ONE, self.encode(moved))]))

    def _fault_actions(self, vec: list[int], out: list[tuple[Action, Branches]]) -> None:
        w, n = self.world_slot, self.n
        if not any(vec[w + _LOSSES : w + _REBOOTS + 1]):
            return
        if not self._in_window(vec):
            return
        timed = self.network.timed
        for ch in range(self.channels) if vec[w + _LOSSES] or vec[w + _DUPLICATES] else ():
            cid = vec[n + ch]
            if not cid:
                continue
            if vec[w + _LOSSES]:
                lost = vec.copy()
                lost[n + ch] = self.steps.pop(cid, 0)[1]
                lost[w + _LOSSES] -= 1
                out.append((Action("lose", ch), [(_ONE, self._settle(self.encode(lost)))]))
            if vec[w + _DUPLICATES]:
                head = self.contents.values[cid][0]
                pushed = self.steps.push(cid, head[0] if timed else head)
                copied = vec.copy()
                copied[w + _DUPLICATES] -= 1
                copied[n + ch] = pushed
                key = OVERFLOW if pushed < 0 else self.encode(copied)
                out.append((Action("duplicate", ch), [(_ONE, key)]))
        for m in self.world.reboot if vec[w + _REBOOTS] else ():
            if vec[m] > 1:
                budget = vec.copy()
                budget[w + _REBOOTS] -= 1
                started: dict[Key, Fraction] = {}
                for p, branch in self.start_afresh(_ONE, budget, m):
                    k = OVERFLOW if branch is None else self.encode(branch)
                    started[k] = started.get(k, Fraction(0)) + p
                rebooted = [(p, k) for k, p in started.items()]
                told = self._told(rebooted, (m,) if self.tell_on_restart else ())
                out.append((Action("reboot", m), told))

    def _settle(self, key: Key) -> Key:
        """A fallen loop stands up once ``stands`` holds."""
        if self.stands is None or not isinstance(key, bytes):
            return key
        vec = self.decode(key)
        slot = self.world_slot + _POSE
        if not ORIENTATIONS[vec[slot]].fallen or not self.stands(View(self, vec)):
            return key
        vec[slot] = ORIENTATIONS.index(Orientation.UPRIGHT)
        return self.encode(vec)

    # -- oracles ------------------------------------------------------------------------------
    def _tell(self, key: Key, modules: Iterable[int]) -> Branches:
        """Every oracle's value told to each of ``modules`` that runs: the outcomes."""
        if not self.oracles or not isinstance(key, bytes):
            return [(_ONE, key)]
        vec = self.decode(key)
        values = self._values(vec)
        branches: list[tuple[Fraction, list[int] | None]] = [(_ONE, vec)]
        for m in modules:
            if vec[m] <= 1:  # crashed or not started
                continue
            for oracle, value in zip(self.oracles, values[m], strict=True):
                branches = [
                    b
                    for p, v in branches
                    for b in ([(p, None)] if v is None else self.tell(p, v, m, oracle.layer, value))
                ]
        merged: dict[Key, Fraction] = {}
        for p, v in branches:
            k = OVERFLOW if v is None else self.encode(v)
            merged[k] = merged.get(k, Fraction(0)) + p
        return [(p, k) for k, p in merged.items()]

    def _told(self, branches: Branches, modules: Iterable[int]) -> Branches:
        """``branches`` with the oracles told to ``modules`` in each."""
        chosen = tuple(modules)
        out: dict[Key, Fraction] = {}
        for p, k in branches:
            for q, told in self._tell(k, chosen):
                settled = self._settle(told)
                out[settled] = out.get(settled, Fraction(0)) + p * q
        return [(p, k) for k, p in out.items()]

    def _values(self, vec: list[int]) -> tuple[tuple[Hashable, ...], ...]:
        """Every module's oracle values in the topology of ``vec`` (memoised on the links)."""
        mask = self.layout.mask(vec)
        found = self._truth.get(mask)
        if found is None:
            topology = self.topology_of(mask)
            found = tuple(tuple(o.value(topology, m) for o in self.oracles) for m in range(self.n))
            self._truth[mask] = found
        return found

    # -- for the checker ------------------------------------------------------------------------
    def por_vocabulary(self) -> Vocabulary:
        """`System`'s transitions (a tick reads the pose) and the world's own.

        A loop that stands up by itself (``stands``) is judged after every step on the whole
        state, and the windows read whole states: with any of them no two transitions are
        independent (everything is expanded, soundly).
        """
        vocab = system_vocabulary(self)
        world = {i: ("w", i) for i in range(6)}

        def tokens(*slots: int) -> frozenset[tuple[str, int]]:
            return frozenset(world[i] for i in slots)

        pose = tokens(_POSE)
        for side in range(len(list(Side))):
            vocab.add((ActionKind.FALL, side), frozenset(), tokens(_POSE, _FALLS), pose)
        vocab.add((ActionKind.TIP, -1), frozenset(), tokens(_POSE, _TIPS), pose)
        vocab.add((ActionKind.LAND, -1), frozenset(), pose, pose)
        for c in range(self.channels):
            chan = frozenset({("h", c), ("t", c)})
            vocab.add((ActionKind.LOSE, c), frozenset(), chan | tokens(_LOSSES), chan)
            vocab.add((ActionKind.DUPLICATE, c), frozenset(), chan | tokens(_DUPLICATES), chan)
        for m in self.world.reboot:
            # A reboot is a restart (module m, its sends, the links its oracles read).
            sends = send_tokens(self, m)
            mine = frozenset({("m", m)})
            vocab.add(
                (ActionKind.REBOOT, m),
                frozenset({("mask", 0)}),
                mine | sends | tokens(_REBOOTS),
                mine | tokens(_REBOOTS),
            )
        windows = (self.stands, self.fault_window, self.fall_window)
        if any(w is not None for w in windows):
            return everything(vocab)
        return vocab

    def module_label(self, module: int) -> Hashable:
        named = any(not o.anonymous for o in self.oracles)
        return (module if named else None, module in self.world.reboot)

    def fairness(self, key: Key, action: Action) -> Hashable | None:
        if action.kind == "land":
            return ("land",)
        return super().fairness(key, action)

    def environmental(self, action: Action) -> bool:
        return action.kind in _WORLD_KINDS or super().environmental(action)

    def describe_action(self, key: Key, action: Action) -> str:
        if action.kind == "fall":
            return f"the loop falls on its {list(Side)[action.a].value} side"
        if action.kind in ("tip", "land"):
            return "the loop tips over" if action.kind == "tip" else "the loop lands"
        if action.kind in ("lose", "duplicate"):
            src, dst = self.channel_ends(action.a)
            msg = self.view(key).channel(action.a)[0]
            return f"{action.kind} {msg!r} {src} -> {dst}"
        if action.kind == "reboot":
            return f"module {action.a} reboots"
        return super().describe_action(key, action)

    def describe_state(self, key: Key) -> str:
        return f"[{self.pose(key)}] " + super().describe_state(key)
