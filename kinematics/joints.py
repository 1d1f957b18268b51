"""The three joints of a SuperBot module, its joint angles as the paper writes them, their limits.

Part of `kinematics.superbot`, which re-exports everything here and sets out the conventions.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

from kinematics.errors import KinematicsError

__all__ = [
    "DEFAULT_ANGLES",
    "Joint",
    "JointAngles",
    "JointLimits",
    "as_angles",
]


class Joint(enum.IntEnum):
    """The three joints of a module, in the paper's order (pitch, roll, yaw)."""

    PITCH = 0
    ROLL = 1
    YAW = 2


class JointAngles(NamedTuple):
    """Joint angles ``{pitch, roll, yaw}`` of one module in degrees, as the paper writes them."""

    pitch: float
    roll: float
    yaw: float

    def __str__(self) -> str:
        return "{" + ", ".join(f"{v:g}" for v in self) + "}"


DEFAULT_ANGLES = JointAngles(0.0, 90.0, 0.0)
"""The default (straight) configuration {0, 90, 0} of Section 2 and Figure 2."""


def as_angles(value: Sequence[float]) -> JointAngles:
    """``value`` as `JointAngles`, checking there are three finite numbers.

    >>> as_angles((30, 90, 30))
    JointAngles(pitch=30.0, roll=90.0, yaw=30.0)
    """
    if len(value) != 3:
        raise KinematicsError(f"joint angles need 3 values (pitch, roll, yaw), got {len(value)}")
    angles = JointAngles(*(float(v) for v in value))
    if not all(math.isfinite(v) for v in angles):
        raise KinematicsError(f"joint angles {tuple(value)} are not all finite numbers")
    return angles


@dataclass(frozen=True, slots=True)
class JointLimits:
    """Range of each joint in degrees, inclusive.

    The defaults are SuperBot's: pitch and yaw turn +-90 degrees from straight and roll +-90
    from its home 90, so roll lies in [0, 180]. Table 3 and the turning rule use exactly
    these extremes (pitch 90, yaw -90, roll 0 and 180).
    """

    pitch: tuple[float, float] = (-90.0, 90.0)
    roll: tuple[float, float] = (0.0, 180.0)
    yaw: tuple[float, float] = (-90.0, 90.0)

    def __post_init__(self) -> None:
        for joint in Joint:
            lo, hi = self.bounds(joint)
            if not lo <= hi:
                raise KinematicsError(f"{joint.name.lower()} limits [{lo:g}, {hi:g}] are empty")

    def bounds(self, joint: Joint) -> tuple[float, float]:
        """``(low, high)`` of ``joint``."""
        return (self.pitch, self.roll, self.yaw)[joint]

    def contains(self, angles: Sequence[float]) -> bool:
        """True when every angle is within its limits."""
        checked = as_angles(angles)
        return all(
            lo <= v <= hi for v, (lo, hi) in zip(checked, map(self.bounds, Joint), strict=True)
        )

    def check(self, angles: Sequence[float], *, where: str = "") -> JointAngles:
        """``angles`` as `JointAngles`, or `KinematicsError` naming the joint beyond its limits.

        >>> JointLimits().check((95, 90, 0))
        Traceback (most recent call last):
        ...
        kinematics.errors.KinematicsError: pitch 95 is beyond its limits [-90, 90]
        """
        checked = as_angles(angles)
        for joint, value in zip(Joint, checked, strict=True):
            lo, hi = self.bounds(joint)
            if not lo <= value <= hi:
                raise KinematicsError(
                    f"{joint.name.lower()} {value:g} is beyond its limits [{lo:g}, {hi:g}]{where}"
                )
        return checked
