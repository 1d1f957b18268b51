"""SuperBot kinematics: geometry, joint conventions and the paper's Eqs 1-4, turning and Table 3.

Pure numpy; imports nothing from ``protocol``, ``sim`` or ``specs`` and not matplotlib. The
simulator builds its bodies from `kinematics.superbot` so the equations and the physics
cannot drift apart.

========================  ==============================================================
``superbot``              the conventions (frames, axes, signs, faces); re-exports the next four
``joints``                `Joint`, `JointAngles`, `JointLimits` (re-exported by ``superbot``)
``geometry``              `Face`, `Body`, `Geometry`, `SUPERBOT` (re-exported by ``superbot``)
``joint_chain``           `Convention`, `PAPER_CONVENTION`, `joint_chain` (re-exported)
``forward``               forward kinematics, `loop_closure` (re-exported by ``superbot``)
``conventions``           the search that chose `PAPER_CONVENTION`
``polygon``               Eqs 2-3 (squeezed n-gon) and the internal angles of Section 5
``gravity``               Eq 4 (as printed and corrected) and beta from a gravity vector
``gait``                  Eq 1: `RollingGait`, accelerometer -> joint angles
``turning``               the roll twist gamma of Section 5
``recovery``              Table 3 as printed, its phases and checks
``recovery_plan``         recovery plans as data (the protocol's JSON), the mirror
``closure``               fast loop kinematics: closure residual, Jacobian, projection
``statics``               floor contact, settling, support margin, holding torques
``plan_checks``           the seven numbered checks of a plan
``repair``                the nearest closing Table 3, closed waypoints
``planner``               fold-span-resume plans for any even loop
``plan_files``            the committed plans (``plans/*.json``)
========================  ==============================================================
"""

from kinematics.errors import KinematicsError
from kinematics.gait import Contact, IndexOrigin, RollingGait, is_fallen_sideways, motor_angles
from kinematics.gravity import gravity_angle, next_gravity_angle, next_gravity_angle_as_printed
from kinematics.polygon import interior_angle, regular_polygon_angles, squeezed_polygon_angles
from kinematics.recovery import TABLE_3, Phase, phase, step_closure, table3_angles
from kinematics.superbot import (
    DEFAULT_ANGLES,
    PAPER_CONVENTION,
    SUPERBOT,
    SUPERBOT_METRES,
    Body,
    Closure,
    Convention,
    Face,
    Geometry,
    Joint,
    JointAngles,
    JointLimits,
    chain_frames,
    loop_closure,
    module_transform,
)
from kinematics.turning import turning_angles

__all__ = [
    "DEFAULT_ANGLES",
    "PAPER_CONVENTION",
    "SUPERBOT",
    "SUPERBOT_METRES",
    "TABLE_3",
    "Body",
    "Closure",
    "Contact",
    "Convention",
    "Face",
    "Geometry",
    "IndexOrigin",
    "Joint",
    "JointAngles",
    "JointLimits",
    "KinematicsError",
    "Phase",
    "RollingGait",
    "chain_frames",
    "gravity_angle",
    "interior_angle",
    "is_fallen_sideways",
    "loop_closure",
    "module_transform",
    "motor_angles",
    "next_gravity_angle",
    "next_gravity_angle_as_printed",
    "phase",
    "regular_polygon_angles",
    "squeezed_polygon_angles",
    "step_closure",
    "table3_angles",
    "turning_angles",
]
