"""Positions, orientations and poses in the world frame, in pybullet's conventions.

Their own module, without pybullet, so that what only computes poses (`sim.layout`, and the
typed configurations of `sim.scenarios.configs` through it) loads without the physics engine;
`sim.world` re-exports them.
"""

from __future__ import annotations

from typing import NamedTuple, TypeAlias

__all__ = ["Pose", "Quat", "Vec3"]

Vec3: TypeAlias = tuple[float, float, float]
Quat: TypeAlias = tuple[float, float, float, float]
"""A quaternion in pybullet's order ``(x, y, z, w)``."""


class Pose(NamedTuple):
    """A position (m) and an orientation quaternion ``(x, y, z, w)``, in the world frame."""

    position: Vec3
    orientation: Quat
