"""Forward kinematics of a SuperBot module, a chain of modules and a loop, and a loop's closure.

Part of `kinematics.superbot`, which re-exports everything here.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from kinematics.errors import KinematicsError
from kinematics.frames import Transform, mate, rotation, rotation_angle, transform
from kinematics.geometry import SUPERBOT, Face, Geometry
from kinematics.joint_chain import PAPER_CONVENTION, Convention, joint_chain
from kinematics.joints import DEFAULT_ANGLES, as_angles

__all__ = [
    "CLOSURE_ANGLE_TOLERANCE",
    "CLOSURE_POSITION_TOLERANCE",
    "Closure",
    "body_transforms",
    "chain_frames",
    "face_transform",
    "loop_closure",
    "module_transform",
]

CLOSURE_POSITION_TOLERANCE = 1e-9
"""A loop is closed when its end meets its start within this fraction of k ..."""
CLOSURE_ANGLE_TOLERANCE = 1e-7
"""... and its end frame is turned from its start frame by less than this many degrees."""


def body_transforms(
    angles: Sequence[float],
    *,
    geometry: Geometry = SUPERBOT,
    convention: Convention = PAPER_CONVENTION,
    check: bool = True,
) -> tuple[Transform, Transform, Transform, Transform]:
    """Frames of the four bodies (`Body` order) in the module frame, at ``angles``.

    Raises `KinematicsError` when an angle is beyond ``geometry.limits`` (unless ``check`` is
    false).
    """
    q = geometry.limits.check(angles) if check else as_angles(angles)
    frames = [transform(origin=(geometry.offset, 0.0, 0.0))]
    for spec in joint_chain(geometry, convention):
        turn = rotation(spec.axis, q[spec.joint] - spec.zero)
        frames.append(frames[-1] @ transform(origin=spec.origin) @ transform(turn))
    return (frames[0], frames[1], frames[2], frames[3])


def face_transform(
    face: Face,
    angles: Sequence[float] = DEFAULT_ANGLES,
    *,
    geometry: Geometry = SUPERBOT,
    convention: Convention = PAPER_CONVENTION,
    check: bool = True,
) -> Transform:
    """The frame of ``face`` (z: outward normal) in the module frame, at ``angles``."""
    spec = geometry.face(face)
    bodies = body_transforms(angles, geometry=geometry, convention=convention, check=check)
    return bodies[spec.body] @ spec.pose


def module_transform(
    angles: Sequence[float],
    *,
    geometry: Geometry = SUPERBOT,
    convention: Convention = PAPER_CONVENTION,
    check: bool = True,
) -> Transform:
    """Forward kinematics of one module: its frame to the frame of the module docked at BACK.

    The result maps coordinates in the frame of the next module (docked BACK to FRONT,
    Section 2) to this module's frame; its translation is the BACK face centre.

    Raises `KinematicsError` when an angle is beyond ``geometry.limits`` (unless ``check`` is
    false).

    >>> module_transform((90, 90, 0))[:3, 3].round(6).tolist()  # FRONT block turned up
    [3.0, 0.0, 9.0]
    """
    back = face_transform(Face.BACK, angles, geometry=geometry, convention=convention, check=check)
    front = geometry.face(Face.FRONT).pose  # the FRONT block's frame is the module frame, moved
    front_in_module = transform(origin=(geometry.offset, 0.0, 0.0)) @ front
    docked = mate(back, twist=convention.docking_twist)
    return docked @ np.linalg.inv(front_in_module)


def chain_frames(
    angles: Sequence[Sequence[float]],
    *,
    base: Transform | None = None,
    geometry: Geometry = SUPERBOT,
    convention: Convention = PAPER_CONVENTION,
    check: bool = True,
) -> npt.NDArray[np.float64]:
    """Module frames of a chain docked BACK of module i to FRONT of module i + 1.

    Returns an ``(n + 1, 4, 4)`` array: the frame of each of the ``n`` modules, then the
    frame a module docked at the last BACK face would have. All are in the coordinates of
    ``base`` (default: the first module's frame).

    Raises `KinematicsError` for an empty chain or an angle beyond the limits (the message
    names the module).
    """
    if len(angles) == 0:
        raise KinematicsError("a chain needs at least 1 module, got 0")
    frames = np.empty((len(angles) + 1, 4, 4))
    frames[0] = np.eye(4) if base is None else base
    for i, q in enumerate(angles):
        if check:
            geometry.limits.check(q, where=f" (module {i})")
        step = module_transform(q, geometry=geometry, convention=convention, check=False)
        frames[i + 1] = frames[i] @ step
    return frames


class Closure(NamedTuple):
    """How far a loop is from closing: the gap between its end and start frames.

    ``position`` is a length in the geometry's unit, ``angle`` the rotation in degrees.
    """

    position: float
    angle: float
    k: float

    def is_closed(self) -> bool:
        """True within `CLOSURE_POSITION_TOLERANCE` (times k) and `CLOSURE_ANGLE_TOLERANCE`."""
        return (
            self.position <= CLOSURE_POSITION_TOLERANCE * self.k
            and self.angle <= CLOSURE_ANGLE_TOLERANCE
        )

    def __str__(self) -> str:
        return f"{self.position / self.k:.3g} k, {self.angle:.3g} deg"


def loop_closure(
    angles: Sequence[Sequence[float]],
    *,
    geometry: Geometry = SUPERBOT,
    convention: Convention = PAPER_CONVENTION,
    check: bool = True,
) -> Closure:
    """The closure error of a loop: module n - 1 docked BACK to FRONT of module 0.

    >>> loop_closure([(30, 90, 30)] * 6).is_closed(), loop_closure([(0, 90, 0)] * 6).angle
    (True, 0.0)
    >>> loop_closure([(90, 90, 90), (0, 90, 0)]).angle  # a U-turn and a straight module
    180.0
    >>> str(loop_closure([(0, 90, 0)] * 6))  # straight: the ends are 6 lengths apart
    '12 k, 0 deg'
    """
    end = chain_frames(angles, geometry=geometry, convention=convention, check=check)[-1]
    return Closure(float(np.linalg.norm(end[:3, 3])), rotation_angle(end), geometry.k)
