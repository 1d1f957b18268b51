"""What the physics needs to know about a SuperBot module, read off the kinematics geometry.

`ModuleLayout` is an adapter, not a second copy of the dimensions: `superbot_layout` reads it
from `kinematics.superbot` (``SUPERBOT_METRES``, ``PAPER_CONVENTION``): the block boxes, the
joint chain FRONT block -> front bracket -> back bracket -> BACK block with its origins, signed
axes and zeros, and the six face frames. Placement uses the kinematics layer's loop forward
kinematics (`kinematics.superbot.chain_frames`).

pybullet's frames: the multibody's base is the FRONT block and links 0-2 are the other bodies
in `kinematics.superbot.Body` order, each link frame on its inbound joint axis (the
kinematics body frames), with the centre of mass there too, so constraint frames are body
frames.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from typing import Literal

import numpy as np
from scipy.spatial.transform import Rotation

from kinematics.polygon import regular_polygon_angles
from kinematics.superbot import (
    PAPER_CONVENTION,
    SUPERBOT_METRES,
    Body,
    Convention,
    Face,
    Geometry,
    Joint,
    Transform,
    body_transforms,
    chain_frames,
    joint_chain,
)
from protocol.topology import Port
from sim.poses import Pose, Quat, Vec3

__all__ = [
    "STANCES",
    "Angles",
    "FaceLayout",
    "JointLayout",
    "ModuleLayout",
    "Stance",
    "superbot_layout",
]

Angles = tuple[float, float, float]
Stance = Literal["module", "side", "left", "right"]
"""How a loop is put on the ground: standing on module 0 (brackets level) or on a docked side,
or lying flat on the floor on the modules' LEFT or RIGHT faces (fallen sideways)."""
STANCES: tuple[Stance, ...] = ("module", "side", "left", "right")


@dataclass(frozen=True, slots=True)
class JointLayout:
    """One revolute joint: origin in its parent body's frame, signed axis, paper zero."""

    joint: Joint
    position: Vec3
    axis: Vec3
    zero: float


@dataclass(frozen=True, slots=True)
class FaceLayout:
    """A connector face: the pybullet link it is on (-1: base) and its frame there."""

    link: int
    position: Vec3
    orientation: Quat


def link_of(body: Body) -> int:
    """The pybullet link index of a kinematics body (the FRONT block is the base, -1)."""
    return int(body) - 1


def _vec(values: Sequence[float] | np.ndarray) -> Vec3:
    return (float(values[0]) + 0.0, float(values[1]) + 0.0, float(values[2]) + 0.0)


def pose_of(frame: Transform) -> Pose:
    """A 4 x 4 transform as a pybullet `Pose`."""
    x, y, z, w = (float(v) for v in Rotation.from_matrix(frame[:3, :3]).as_quat())
    return Pose(_vec(frame[:3, 3]), (x, y, z, w))


@dataclass(frozen=True)
class ModuleLayout:
    """Blocks, joints, faces and convention of one module, in pybullet's terms (metres)."""

    geometry: Geometry
    convention: Convention
    joints: tuple[JointLayout, JointLayout, JointLayout]
    """FRONT block to BACK block (links 0, 1, 2)."""
    faces: dict[Port, FaceLayout]
    block_size: float
    """Edge of each k-cube block, m."""
    block_centres: tuple[Vec3, Vec3]
    """Centre of the FRONT and BACK block boxes in their body frames."""
    sensor_link: int = link_of(Body.FRONT_BLOCK)
    """The accelerometer's link: the FRONT block, rigid with the module frame (Figure 2)."""

    def to_joint(self, angles: Sequence[float]) -> Angles:
        """Paper degrees ``(pitch, roll, yaw)`` to joint radians, in link order."""
        q = [np.radians(angles[j.joint] - j.zero) for j in self.joints]
        return (float(q[0]), float(q[1]), float(q[2]))

    def from_joint(self, q: Sequence[float]) -> Angles:
        """Joint radians in link order to paper degrees ``(pitch, roll, yaw)``."""
        out = [0.0, 0.0, 0.0]
        for j, v in zip(self.joints, q, strict=True):
            out[j.joint] = float(np.degrees(v)) + j.zero
        return (out[0], out[1], out[2])

    def regular_angles(self, n: int) -> Angles:
        """Joint angles of every module of a regular ``n``-module loop ({30, 90, 30} at 6)."""
        pitch, roll, yaw = regular_polygon_angles(n)[0]
        return (pitch, roll, yaw)

    def block_frames(self, angles: Sequence[float]) -> tuple[Transform, Transform]:
        """FRONT and BACK block body frames in the module frame, at ``angles``."""
        bodies = body_transforms(angles, geometry=self.geometry, convention=self.convention)
        return bodies[Body.FRONT_BLOCK], bodies[Body.BACK_BLOCK]

    def standing_loop_poses(
        self,
        angles: Sequence[Sequence[float]],
        *,
        on: Stance = "module",
        clearance: float = 0.001,
    ) -> list[Pose]:
        """World poses of the FRONT blocks (the bases) of a loop standing on the ground.

        The module frames come from the kinematics loop forward kinematics. The loop's axle
        (the pitch axis) is turned to world y, so it rolls along x. ``on="module"``: module 0
        lies on the ground, its brackets horizontal and its UP face up (the rest pose the
        gait of `kinematics.gait` starts from; the loop stands on two block edges).
        ``on="side"``: the docked pair of module n-1's BACK block and module 0's FRONT block
        lies flat (the lowest rest pose). ``on="left"`` / ``"right"``: the loop lies flat on the
        floor, every module's LEFT (RIGHT) face down, module 0 towards -x (fallen sideways, the
        start of a recovery).
        """
        frames = chain_frames(angles, geometry=self.geometry, convention=self.convention)[:-1]
        blocks = [f @ b for f, a in zip(frames, angles, strict=True) for b in self.block_frames(a)]
        centres = [self._block_centre(i % 2, b) for i, b in enumerate(blocks)]
        middle = np.mean(centres, axis=0)
        axle = frames[0][:3, :3] @ np.asarray(self.joints[0].axis)
        if on in ("module", "left", "right"):
            bracket = (
                frames[0]
                @ body_transforms(angles[0], geometry=self.geometry, convention=self.convention)[
                    Body.FRONT_BRACKET
                ]
            )
            down = -bracket[:3, 2]
        else:
            down = (centres[-1] + centres[0]) / 2 - middle
        if on in ("left", "right"):  # the axle is the module's -y: LEFT down puts it up
            up = 1.0 if on == "left" else -1.0
            turn, _ = Rotation.align_vectors([[0, 0, up], [-1, 0, 0]], [axle, down])
        else:
            turn, _ = Rotation.align_vectors([[0, 1, 0], [0, 0, -1]], [axle, down])
        world = np.eye(4)
        world[:3, :3] = turn.as_matrix()
        world[:3, 3] = -turn.apply(middle)
        world[2, 3] += clearance - self._lowest_corner([world @ b for b in blocks])
        return [pose_of(world @ blocks[2 * i]) for i in range(len(frames))]

    def _lowest_corner(self, blocks: Sequence[Transform]) -> float:
        """The lowest z of any corner of the FRONT/BACK block boxes (alternating) given."""
        half = self.block_size / 2
        return float(
            min(
                (b @ np.append(np.add(self.block_centres[i % 2], half * c), 1.0))[2]
                for i, b in enumerate(blocks)
                for c in np.array(list(np.ndindex(2, 2, 2))) * 2 - 1
            )
        )

    def _block_centre(self, which: int, frame: Transform) -> np.ndarray:
        centre: np.ndarray = frame @ np.append(self.block_centres[which], 1.0)
        return centre[:3]


@cache
def superbot_layout(
    geometry: Geometry = SUPERBOT_METRES, convention: Convention = PAPER_CONVENTION
) -> ModuleLayout:
    """The paper's SuperBot module (k = 6 in, in metres) under the paper's convention."""
    chain = joint_chain(geometry, convention)
    joints = tuple(JointLayout(s.joint, _vec(s.origin), _vec(s.axis), s.zero) for s in chain)
    faces = {}
    for face in Face:
        spec = geometry.face(face)
        pose = pose_of(spec.pose)
        faces[Port(int(face))] = FaceLayout(link_of(spec.body), pose.position, pose.orientation)
    boxes = [geometry.box(Body.FRONT_BLOCK), geometry.box(Body.BACK_BLOCK)]
    assert boxes[0] is not None and boxes[1] is not None  # blocks always have a box
    return ModuleLayout(
        geometry=geometry,
        convention=convention,
        joints=(joints[0], joints[1], joints[2]),
        faces=faces,
        block_size=float(boxes[0].size[0]),
        block_centres=(_vec(boxes[0].centre), _vec(boxes[1].centre)),
    )
