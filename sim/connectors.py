"""Connector faces and docking: fixed constraints with a strength between two aligned faces.

A `Face` is a frame fixed to one link of a body, its z axis the outward normal of the
connector. Two faces *mate* when their origins coincide, their normals are opposite and their
in-plane axes agree up to a quarter turn (SuperBot's genderless connectors are four-fold
symmetric). `alignment` measures how far two faces are from mating; `dock` joins them with a
``JOINT_FIXED`` constraint whose ``maxForce`` is the connector strength, snapped to the nearest
quarter turn, and refuses faces outside a `DockTolerance`; `Connector.undock` removes it. While
docked, the two links do not collide with each other.

A connector can break: with a ``break_force`` (N), `Connector.overloaded` compares the load the
constraint carried in the last physics step (`Connector.load`: the magnitude of its force, plus
its torque over a lever of half a face, ``break_lever``) with it, and `Connector.check_break`
undocks it when it is exceeded. ``None`` (the default): it never breaks.

Examples
--------
>>> from sim.world import World
>>> with World() as world:
...     a = world.add_box(half_extents=(0.1, 0.1, 0.1), mass=1.0, position=(0, 0, 0.1))
...     b = world.add_box(half_extents=(0.1, 0.1, 0.1), mass=1.0, position=(0.2, 0, 0.1))
...     east = Face(a, -1, (0.1, 0.0, 0.0), quat_from_axis_angle((0, 1, 0), math.pi / 2))
...     west = Face(b, -1, (-0.1, 0.0, 0.0), quat_from_axis_angle((0, 1, 0), -math.pi / 2))
...     round(alignment(world, east, west).distance, 6)
...     connector = dock(world, east, west, strength=500.0)
...     connector.docked
...     connector.undock()
...     connector.docked
0.0
True
False
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import pybullet as pb

from protocol.topology import End
from sim.params import DEFAULT_STRENGTH, DockTolerance
from sim.world import Pose, Quat, Vec3, World, rotation_matrix

__all__ = [
    "DEFAULT_STRENGTH",
    "Alignment",
    "Connector",
    "DockTolerance",
    "DockingError",
    "Face",
    "Wiring",
    "alignment",
    "dock",
    "dock_if_aligned",
    "face_pose",
    "quat_from_axis_angle",
]


class DockingError(ValueError):
    """Two faces were asked to dock but are not aligned within the tolerance."""


def quat_from_axis_angle(axis: Vec3, angle: float) -> Quat:
    """The quaternion ``(x, y, z, w)`` of a rotation by ``angle`` radians about ``axis``."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    s = math.sin(angle / 2.0)
    return (float(a[0] * s), float(a[1] * s), float(a[2] * s), math.cos(angle / 2.0))


@dataclass(frozen=True, slots=True)
class Face:
    """A connector frame on ``link`` of ``body`` (-1: base), relative to the link's COM frame.

    ``position`` is the face centre and ``orientation`` turns the link's COM frame into the
    face frame, whose z axis is the outward normal.
    """

    body: int
    link: int
    position: Vec3
    orientation: Quat


class Alignment(NamedTuple):
    """How far two faces are from mating."""

    distance: float
    """Distance between the face centres, m."""
    axis_deg: float
    """Angle between one normal and the reverse of the other, degrees."""
    rotation_deg: float
    """Twist about the normal away from the nearest quarter turn, degrees."""
    quarter_turns: int
    """The nearest quarter turn (0-3) of face b about face a's flipped normal."""

    def within(self, tolerance: DockTolerance) -> bool:
        """Whether this alignment is within ``tolerance``."""
        return (
            self.distance <= tolerance.distance
            and self.axis_deg <= tolerance.axis_deg
            and self.rotation_deg <= tolerance.rotation_deg
        )


_FLIP = quat_from_axis_angle((0.0, 1.0, 0.0), math.pi)
"""Turns a face frame into the frame its mate must have: normal reversed about the face's y
axis, so two faces whose y axes agree mate at quarter turn 0."""


def face_pose(world: World, face: Face) -> Pose:
    """The face frame in world coordinates."""
    com = world.pose(face.body, face.link)
    position, orientation = pb.multiplyTransforms(
        com.position, com.orientation, face.position, face.orientation
    )
    return Pose(tuple(map(float, position)), tuple(map(float, orientation)))  # type: ignore[arg-type]


def _mate_frame(face: Face, quarter_turns: int) -> tuple[Vec3, Quat]:
    """The frame, in ``face``'s link COM frame, that a mating face must coincide with."""
    turn = quat_from_axis_angle((0.0, 0.0, 1.0), quarter_turns * math.pi / 2.0)
    _, flipped = pb.multiplyTransforms((0, 0, 0), face.orientation, (0, 0, 0), _FLIP)
    _, mate = pb.multiplyTransforms((0, 0, 0), flipped, (0, 0, 0), turn)
    return face.position, tuple(map(float, mate))  # type: ignore[return-value]


def alignment(world: World, a: Face, b: Face) -> Alignment:
    """Distance, normal error and twist error between faces ``a`` and ``b`` right now."""
    pa, pb_ = face_pose(world, a), face_pose(world, b)
    ra, rb = rotation_matrix(pa.orientation), rotation_matrix(pb_.orientation)
    distance = float(np.linalg.norm(np.subtract(pa.position, pb_.position)))
    cos_axis = float(np.clip(-ra[:, 2] @ rb[:, 2], -1.0, 1.0))
    # b's frame seen from a's flipped frame: its twist about the shared normal.
    mate = ra @ rotation_matrix(_FLIP)
    rel = mate.T @ rb
    twist = math.degrees(math.atan2(rel[1, 0], rel[0, 0])) % 360.0
    quarter = round(twist / 90.0) % 4
    off = abs((twist - 90.0 * quarter + 180.0) % 360.0 - 180.0)
    return Alignment(distance, math.degrees(math.acos(cos_axis)), off, quarter)


@dataclass(eq=False)
class Connector:
    """A docked pair of faces: a fixed constraint with a strength, undocked on command."""

    world: World
    a: Face
    b: Face
    strength: float
    quarter_turns: int
    constraint: int | None = field(default=None)
    break_force: float | None = None
    """Load (N) above which the connector breaks (`check_break`); ``None``: never."""
    break_lever: float = 0.038
    """Metres: a torque ``tau`` about the face counts as a load ``tau / break_lever`` (half
    the half-width of a 6 in face: where a latch holding the face sits)."""

    @property
    def docked(self) -> bool:
        """Whether the constraint is in place."""
        return self.constraint is not None

    def undock(self) -> None:
        """Remove the constraint (idempotent); the two faces' links collide again."""
        if self.constraint is not None:
            cid = self.world.client
            pb.removeConstraint(self.constraint, physicsClientId=cid)
            self.constraint = None
            pb.setCollisionFilterPair(
                self.a.body, self.b.body, self.a.link, self.b.link, 1, physicsClientId=cid
            )

    def load(self) -> float:
        """The load the constraint carried in the last physics step, N: the magnitude of its
        force plus that of its torque over ``break_lever`` (0 when undocked)."""
        if self.constraint is None:
            return 0.0
        state = pb.getConstraintState(self.constraint, physicsClientId=self.world.client)
        force = math.sqrt(sum(float(v) ** 2 for v in state[:3]))
        torque = math.sqrt(sum(float(v) ** 2 for v in state[3:6]))
        return force + torque / self.break_lever

    def check_break(self) -> bool:
        """Undock if the last step's load exceeded ``break_force``; whether it broke now."""
        if self.constraint is None or self.break_force is None:
            return False
        if self.load() <= self.break_force:
            return False
        self.undock()
        return True

    def set_strength(self, strength: float) -> None:
        """Change the maximum force the connector can hold, N."""
        self.strength = strength
        if self.constraint is not None:
            pb.changeConstraint(
                self.constraint, maxForce=strength, physicsClientId=self.world.client
            )


_DOCKING = DockTolerance()
"""The tolerance `dock` checks by default."""


def dock(
    world: World,
    a: Face,
    b: Face,
    *,
    strength: float = DEFAULT_STRENGTH,
    tolerance: DockTolerance | None = _DOCKING,
) -> Connector:
    """Join faces ``a`` and ``b`` with a fixed constraint of ``strength`` newtons.

    Raises `DockingError` if they are not aligned within ``tolerance`` (``None``: dock
    wherever they are, snapping to the nearest quarter turn; used when assembling a loop from
    its forward-kinematics pose, whose closure error is reported separately).
    """
    if strength <= 0:
        raise DockingError(f"connector strength must be positive, got {strength}")
    found = alignment(world, a, b)
    if tolerance is not None and not found.within(tolerance):
        raise DockingError(
            f"faces not aligned: {found.distance * 1000:.1f} mm apart, normals "
            f"{found.axis_deg:.1f} deg, twist {found.rotation_deg:.1f} deg off"
        )
    position, orientation = _mate_frame(a, found.quarter_turns)
    constraint = pb.createConstraint(
        parentBodyUniqueId=a.body,
        parentLinkIndex=a.link,
        childBodyUniqueId=b.body,
        childLinkIndex=b.link,
        jointType=pb.JOINT_FIXED,
        jointAxis=(0.0, 0.0, 0.0),
        parentFramePosition=position,
        childFramePosition=b.position,
        parentFrameOrientation=orientation,
        childFrameOrientation=b.orientation,
        physicsClientId=world.client,
    )
    pb.changeConstraint(constraint, maxForce=strength, physicsClientId=world.client)
    # Docked links are one rigid piece: contacts between them would fight the constraint
    # (they opened a 6-module loop's joints by 3 mm while rolling).
    pb.setCollisionFilterPair(a.body, b.body, a.link, b.link, 0, physicsClientId=world.client)
    return Connector(world, a, b, strength, found.quarter_turns, int(constraint))


def dock_if_aligned(
    world: World,
    a: Face,
    b: Face,
    *,
    strength: float = DEFAULT_STRENGTH,
    tolerance: DockTolerance | None = None,
) -> Connector | None:
    """Dock ``a`` and ``b`` if they are aligned within ``tolerance`` right now, else ``None``.

    What a self-reconfiguring module does each control step while it seeks a neighbour.
    """
    tolerance = tolerance or DockTolerance()
    if not alignment(world, a, b).within(tolerance):
        return None
    return dock(world, a, b, strength=strength, tolerance=tolerance)


class Wiring:
    """Which module port is docked to which: the connectors of a set of modules, by `End`.

    `neighbour` is what `sim.bridge.Bridge` asks before delivering a message: the docked face
    across from a port *right now* (``None`` once its connector is undocked).
    """

    def __init__(self) -> None:
        self._across: dict[End, tuple[End, Connector]] = {}

    def add(self, a: End, b: End, connector: Connector) -> None:
        """Record that ``connector`` joins port ``a`` to port ``b``."""
        for end in (a, b):
            if end in self._across and self._across[end][1].docked:
                raise DockingError(f"port {end} is already docked")
        self._across[a] = (b, connector)
        self._across[b] = (a, connector)

    def neighbour(self, end: End) -> End | None:
        """The docked port across from ``end``, or ``None``."""
        found = self._across.get(end)
        if found is None or not found[1].docked:
            return None
        return found[0]

    def connector(self, end: End) -> Connector | None:
        """The connector at ``end`` (docked or not), if one was ever made there."""
        found = self._across.get(end)
        return None if found is None else found[1]

    def pairs(self) -> list[tuple[End, End, Connector]]:
        """Every connector with its two ends, each once, in the order they were added."""
        seen: dict[int, tuple[End, End, Connector]] = {}
        for end, (other, connector) in self._across.items():
            seen.setdefault(id(connector), (end, other, connector))
        return list(seen.values())

    def connectors(self) -> list[Connector]:
        """Every connector, each once, in the order they were added."""
        seen: dict[int, Connector] = {}
        for _, connector in self._across.values():
            seen.setdefault(id(connector), connector)
        return list(seen.values())
