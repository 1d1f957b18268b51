"""SuperBot module geometry: its faces and bodies, the blocks' boxes, the face frames, `Geometry`.

Part of `kinematics.superbot`, which re-exports everything here and sets out the conventions
(the module frame, where each face sits).
"""

from __future__ import annotations

import enum
import functools
import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from kinematics.errors import KinematicsError
from kinematics.frames import Transform, rotation, transform
from kinematics.joints import JointLimits

__all__ = [
    "INCH",
    "SUPERBOT",
    "SUPERBOT_METRES",
    "Body",
    "Box",
    "Face",
    "FaceSpec",
    "Geometry",
]

INCH = 0.0254
"""Metres per inch."""

_X, _Y, _Z = np.eye(3)


class Face(enum.IntEnum):
    """The six faces (connectors) of a module, numbered as ``protocol.topology.Port``."""

    FRONT = 0
    BACK = 1
    LEFT = 2
    RIGHT = 3
    UP = 4
    DOWN = 5


class Body(enum.IntEnum):
    """The four rigid bodies of a module, FRONT to BACK (the pybullet base and links 0-2)."""

    FRONT_BLOCK = 0
    FRONT_BRACKET = 1
    BACK_BRACKET = 2
    BACK_BLOCK = 3


class Box(NamedTuple):
    """A box-shaped body: centre and full size (x, y, z), in the body's own frame."""

    centre: tuple[float, float, float]
    size: tuple[float, float, float]


class FaceSpec(NamedTuple):
    """Where a face is: its body, and the face frame (z: outward normal) in that body's frame."""

    face: Face
    body: Body
    pose: Transform


@dataclass(frozen=True, slots=True)
class Geometry:
    """Dimensions of a SuperBot module and its joint limits (Section 2, Figure 2).

    Parameters
    ----------
    k : float
        The module's unit length: {length, width, height} = {2k, k, k}. The paper's k is 6 in.
    unit : str
        Name of the length unit of ``k`` (for messages and plots).
    joint_offset : float, optional
        Distance from the FRONT face to the pitch axis (and from the BACK face to the yaw
        axis); default k/2, the centre of each k-cube. Any value in [0, k] closes the loop
        wherever the default does (``tests/kinematics/test_conventions.py``), and k/2 gives
        the paper's block dimensions in steps 4 and 5 of Table 3.
    limits : JointLimits
        Joint ranges, degrees.
    """

    k: float = 6.0
    unit: str = "in"
    joint_offset: float | None = None
    limits: JointLimits = field(default_factory=JointLimits)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.k) and self.k > 0):
            raise KinematicsError(f"k must be a positive length, got {self.k}")
        if self.joint_offset is not None and not 0 <= self.joint_offset <= self.k:
            raise KinematicsError(
                f"joint_offset {self.joint_offset:g} must lie in [0, k] = [0, {self.k:g}]"
            )

    @property
    def length(self) -> float:
        """2k: FRONT face to BACK face of a straight module."""
        return 2 * self.k

    @property
    def width(self) -> float:
        """k: LEFT face to RIGHT face."""
        return self.k

    @property
    def height(self) -> float:
        """k: DOWN face to UP face."""
        return self.k

    @property
    def offset(self) -> float:
        """The joint offset in use (``joint_offset`` or k/2)."""
        return self.k / 2 if self.joint_offset is None else self.joint_offset

    def scaled(self, factor: float, unit: str) -> Geometry:
        """The same module measured in another unit (``factor`` new units per old unit)."""
        offset = None if self.joint_offset is None else self.joint_offset * factor
        return Geometry(self.k * factor, unit, offset, self.limits)

    def box(self, body: Body) -> Box | None:
        """The k-cube of a block in its body frame; ``None`` for a bracket (no volume)."""
        if body is Body.FRONT_BLOCK:
            return Box((self.k / 2 - self.offset, 0.0, 0.0), (self.k,) * 3)
        if body is Body.BACK_BLOCK:
            return Box((self.offset - self.k / 2, 0.0, 0.0), (self.k,) * 3)
        return None

    def face(self, face: Face) -> FaceSpec:
        """The body carrying ``face`` and the face frame in that body's frame.

        >>> SUPERBOT.face(Face.BACK).pose[:3, 2].round(6).tolist()  # outward normal
        [1.0, 0.0, 0.0]
        """
        return _face_specs(self)[face]


@functools.cache
def _face_specs(geometry: Geometry) -> dict[Face, FaceSpec]:
    a, h = geometry.offset, geometry.k / 2
    side = h - a  # the FRONT block's centre in its own frame
    spec: dict[Face, tuple[Body, tuple[float, float, float], npt.NDArray[np.float64]]] = {
        Face.FRONT: (Body.FRONT_BLOCK, (-a, 0.0, 0.0), rotation(_Y, -90)),
        Face.BACK: (Body.BACK_BLOCK, (a, 0.0, 0.0), rotation(_Y, 90)),
        Face.LEFT: (Body.FRONT_BLOCK, (side, h, 0.0), rotation(_X, -90)),
        Face.RIGHT: (Body.FRONT_BLOCK, (side, -h, 0.0), rotation(_X, 90)),
        Face.UP: (Body.FRONT_BLOCK, (side, 0.0, h), np.eye(3)),
        Face.DOWN: (Body.FRONT_BLOCK, (side, 0.0, -h), rotation(_X, 180)),
    }
    return {
        face: FaceSpec(face, body, _frozen(transform(turn, origin)))
        for face, (body, origin, turn) in spec.items()
    }


def _frozen(array: Transform) -> Transform:
    """``array`` made read-only (it is shared by a cache)."""
    array.flags.writeable = False
    return array


SUPERBOT = Geometry()
"""The paper's module, k = 6 in, lengths in inches."""
SUPERBOT_METRES = SUPERBOT.scaled(INCH, "m")
"""The paper's module in metres (k = 0.1524 m), for the simulator."""
