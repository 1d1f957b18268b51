"""The turning gait (section 5): the rolling gait with the roll twist gamma, as a mapping.

A module in TURN does what it does in ROLL (Eq 1: its own accelerometer reading picks its
orientation index, `kinematics.gait.RollingGait`, index 0 on the lowest corner) and takes that
index's angles from the *turned* squeezed pose (`kinematics.turning.turning_angles`):

    roll_1 = 90 - gamma,  roll_2 = 90 + gamma                 (the next two to land)
    roll_(n/2+1) = 90 + gamma,  roll_(n/2+2) = 90 - gamma     (the counter-balance, optional)

so a module twists as it becomes index 1 or 2, "just before it touches the ground", and
untwists as it leaves them. No ids and no messages, like the rolling gait. The paper also
weakened the motors while turning (section 7.1); `WEAK_TORQUE` is the share of the joint
torque kept in TURN when a run asks for it (the paper gives no figure: a guess).

Examples
--------
>>> from sim.layout import superbot_layout
>>> [roll for _, roll, _ in turning_pose(6, 90.0, superbot_layout(), 10.0)]
[90.0, 80.0, 100.0, 90.0, 100.0, 80.0]
>>> [roll for _, roll, _ in turning_pose(6, 90.0, superbot_layout(), 10.0, counter_balance=False)]
[90.0, 80.0, 100.0, 90.0, 90.0, 90.0]
"""

from __future__ import annotations

import math

from kinematics.gait import IndexOrigin, RollingGait, is_fallen_sideways
from kinematics.polygon import squeezed_polygon_angles
from kinematics.turning import turning_angles
from sim.controllers import Angles, GaitMapping
from sim.layout import ModuleLayout

__all__ = ["WEAK_TORQUE", "turning_mapping", "turning_pose"]

WEAK_TORQUE = 0.5
"""Share of the joint torque a module keeps in TURN with weakened motors ("the speed of
rolling during turning is decreased by reducing the strength of the motor", section 7.1; no
figure is given: half is a guess)."""


def turning_pose(
    n: int, theta: float, layout: ModuleLayout, gamma: float, *, counter_balance: bool = True
) -> list[Angles]:
    """The angles of each orientation index while turning (degrees)."""
    shape = squeezed_polygon_angles(n, theta, limits=layout.geometry.limits)
    turned = turning_angles(shape, gamma, counter_balance=counter_balance, geometry=layout.geometry)
    return [(a.pitch, a.roll, a.yaw) for a in turned]


def turning_mapping(
    n: int, theta: float, layout: ModuleLayout, *, gamma: float, counter_balance: bool = True
) -> GaitMapping:
    """Eq 1 with the twist: a reading to the turned angles of its orientation index."""
    if not math.isfinite(gamma):
        raise ValueError(f"gamma must be finite, got {gamma}")
    gait = RollingGait(
        n,
        theta,
        geometry=layout.geometry,
        convention=layout.convention,
        origin=IndexOrigin.CORNER,
    )
    pose = turning_pose(n, theta, layout, gamma, counter_balance=counter_balance)

    def mapping(reading: tuple[float, float, float]) -> Angles | None:
        if is_fallen_sideways(reading):
            return None
        index = gait.index(reading)
        return None if index is None else pose[index]

    return mapping
