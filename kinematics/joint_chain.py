"""How the paper's joint angles turn a module's bodies (`Convention`), and the joint chain it gives.

Part of `kinematics.superbot`, which re-exports everything here and sets out the signs; the
search that chose `PAPER_CONVENTION` is `kinematics.conventions`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from kinematics.errors import KinematicsError
from kinematics.geometry import SUPERBOT, Body, Face, Geometry
from kinematics.joints import Joint

__all__ = [
    "PAPER_CONVENTION",
    "Convention",
    "JointSpec",
    "joint_chain",
]

_X, _Y, _Z = np.eye(3)


class JointSpec(NamedTuple):
    """One revolute joint of the FRONT-to-BACK chain of bodies (for building a multibody).

    The child's frame is the parent's frame moved by ``origin`` (parent coordinates), then
    turned right-handedly about ``axis`` by ``radians(angle - zero)``, ``angle`` being the
    paper's value of ``joint`` in degrees. The sign convention is folded into ``axis``.
    """

    joint: Joint
    parent: Body
    child: Body
    origin: tuple[float, float, float]
    axis: tuple[float, float, float]
    zero: float


@dataclass(frozen=True, slots=True)
class Convention:
    """How the paper's joint angles turn the bodies: the choices Section 2 leaves open.

    Parameters
    ----------
    pitch_end : Face
        The end (FRONT or BACK) whose block turns on the pitch joint; yaw is at the other.
    pitch_sign, yaw_sign : int
        +1 when a positive angle turns the outboard block right-handedly about the module's
        +y axis (towards DOWN), -1 when it bends the module towards UP.
    roll_sign : int
        +1 when a positive roll turns the BACK half right-handedly about +x.
    roll_home : float
        The roll angle at which the yaw axis is parallel to the pitch axis (straight pose).
    docking_twist : float
        Turn about the face normal between a BACK face and the FRONT face docked to it, a
        multiple of 90 degrees (the connectors are square).
    name : str
        A label for reports.
    """

    pitch_end: Face = Face.FRONT
    pitch_sign: int = -1
    yaw_sign: int = -1
    roll_sign: int = 1
    roll_home: float = 90.0
    docking_twist: float = 0.0
    name: str = "paper"

    def __post_init__(self) -> None:
        if self.pitch_end not in (Face.FRONT, Face.BACK):
            raise KinematicsError(f"pitch_end must be FRONT or BACK, got {self.pitch_end.name}")
        for label in ("pitch_sign", "yaw_sign", "roll_sign"):
            if getattr(self, label) not in (1, -1):
                raise KinematicsError(f"{label} must be +1 or -1, got {getattr(self, label)}")
        if self.docking_twist % 90 != 0:
            raise KinematicsError(
                f"docking_twist must be a multiple of 90 degrees, got {self.docking_twist:g}"
            )

    @property
    def joint_order(self) -> tuple[Joint, Joint, Joint]:
        """The joints from the FRONT block to the BACK block."""
        if self.pitch_end is Face.FRONT:
            return (Joint.PITCH, Joint.ROLL, Joint.YAW)
        return (Joint.YAW, Joint.ROLL, Joint.PITCH)

    def sign(self, joint: Joint) -> int:
        """The sign of ``joint`` against its base axis (+y for pitch and yaw, +x for roll)."""
        return (self.pitch_sign, self.roll_sign, self.yaw_sign)[joint]

    def zero(self, joint: Joint) -> float:
        """The paper's angle of ``joint`` at the straight pose (0, ``roll_home``, 0)."""
        return self.roll_home if joint is Joint.ROLL else 0.0

    def axis(self, joint: Joint) -> npt.NDArray[np.float64]:
        """The signed axis of ``joint`` in its parent body's frame (a positive angle turns
        right-handedly about it)."""
        base = _X if joint is Joint.ROLL else _Y
        return self.sign(joint) * base


PAPER_CONVENTION = Convention()
"""The convention chosen by the search of `kinematics.conventions`.

Pitch at the FRONT end, hopCount rising towards BACK, no docking twist: it closes the regular
hexagon and steps 1-4 and 9 of Table 3 exactly, and no candidate closes steps 5-8. Under it,
with the default joint offset, step 4 is the {3k, 2k, 2k} block of Section 4. The signs are
fixed by the text of Section 2 (see `kinematics.superbot`); closure cannot tell a convention
from its mirror image.
"""


@functools.cache
def joint_chain(
    geometry: Geometry = SUPERBOT, convention: Convention = PAPER_CONVENTION
) -> tuple[JointSpec, JointSpec, JointSpec]:
    """The module's three joints, FRONT block to BACK block, for building a multibody.

    The FRONT block's frame sits on the first joint's axis (the block centre at the default
    offset), each bracket's on its inbound joint, the BACK block's on the last joint's axis.

    >>> [(s.joint.name, s.origin, s.axis) for s in joint_chain()]  # doctest: +NORMALIZE_WHITESPACE
    [('PITCH', (0.0, 0.0, 0.0), (0.0, -1.0, 0.0)),
     ('ROLL', (3.0, 0.0, 0.0), (1.0, 0.0, 0.0)),
     ('YAW', (3.0, 0.0, 0.0), (0.0, -1.0, 0.0))]
    """
    run = geometry.k - geometry.offset
    origins = ((0.0, 0.0, 0.0), (run, 0.0, 0.0), (run, 0.0, 0.0))
    specs = [
        JointSpec(
            joint,
            Body(i),
            Body(i + 1),
            origin,
            tuple(float(v) + 0.0 for v in convention.axis(joint)),  # type: ignore[arg-type]
            convention.zero(joint),
        )
        for i, (joint, origin) in enumerate(zip(convention.joint_order, origins, strict=True))
    ]
    return (specs[0], specs[1], specs[2])
