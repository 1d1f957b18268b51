"""SuperBot geometry, joint conventions and forward kinematics of a module, a chain and a loop.

Section 2 of the paper gives a module of size {length, width, height} = {2k, k, k}, k = 6 in,
three joints (pitch, roll, yaw) with the default {0, 90, 0} and the regular hexagon
{30, 90, 30} x 6. Everything else a simulator needs is pinned down here, once:

* **Bodies.** A module is four rigid bodies in series, FRONT to BACK: the FRONT block (a k-cube
  carrying the FRONT face), the front bracket, the back bracket, the BACK block (a k-cube
  carrying the BACK face). The pitch joint joins the FRONT block to the front bracket, the
  roll joint the two brackets, the yaw joint the back bracket to the BACK block (with
  ``Convention.pitch_end = Face.BACK`` pitch and yaw swap ends).
* **Module frame.** Origin at the centre of the FRONT face; x along the module towards BACK,
  y towards LEFT, z towards UP (right-handed). It is rigid with the FRONT block; it is the
  module's "local coordinate frame" of Figure 2 (z points into the loop) and the frame the
  accelerometer reads in. ``module_transform`` maps one module frame to the next module's
  across a BACK-to-FRONT docking.
* **Joint axes** (at the straight pose): pitch about y at distance ``joint_offset`` (default
  k/2, the block's centre) from the FRONT face; roll about x at the middle (x = k); yaw about
  y at ``joint_offset`` from the BACK face. At roll = 90 (``Convention.roll_home``) the yaw
  axis is parallel to the pitch axis, so both bend the module in its x-z plane; roll = 0 or
  180 turns the yaw axis to -z or +z.
* **Signs** (``PAPER_CONVENTION``): positive pitch and positive yaw both bend the module
  towards its UP face (the inside of the loop); positive roll turns the BACK half
  anticlockwise about +x. Seen from the RIGHT side, with FRONT on the left, positive pitch
  turns the FRONT block clockwise and positive yaw the BACK block anticlockwise relative to
  the middle of the module, as Section 2 says; the loop indices then run anticlockwise.
* **Faces.** Each face frame has its origin at the face centre and its z-axis along the
  outward normal. LEFT, RIGHT, UP and DOWN sit on the FRONT block (the paper does not say
  which half carries them, and nothing in it uses them). Two faces dock when their frames are
  related by a half-turn about their y-axes, then ``docking_twist`` about the normal.

The code is in four modules, re-exported here: `kinematics.joints` (`Joint`, `JointAngles`,
`JointLimits`), `kinematics.geometry` (`Face`, `Body`, `Geometry`, `SUPERBOT`),
`kinematics.joint_chain` (`Convention`, `PAPER_CONVENTION`, `joint_chain`) and
`kinematics.forward` (`module_transform`, `chain_frames`, `loop_closure`).

Examples
--------
>>> hexagon = [JointAngles(30, 90, 30)] * 6
>>> loop_closure(hexagon).is_closed()
True
>>> module_transform(DEFAULT_ANGLES)[:3, 3].round(6).tolist()  # straight: one length on
[12.0, 0.0, 0.0]
"""

from __future__ import annotations

from kinematics.errors import KinematicsError
from kinematics.forward import (
    CLOSURE_ANGLE_TOLERANCE,
    CLOSURE_POSITION_TOLERANCE,
    Closure,
    body_transforms,
    chain_frames,
    face_transform,
    loop_closure,
    module_transform,
)
from kinematics.frames import Transform, mate, rotation, rotation_angle, transform
from kinematics.geometry import (
    INCH,
    SUPERBOT,
    SUPERBOT_METRES,
    Body,
    Box,
    Face,
    FaceSpec,
    Geometry,
)
from kinematics.joint_chain import PAPER_CONVENTION, Convention, JointSpec, joint_chain
from kinematics.joints import DEFAULT_ANGLES, Joint, JointAngles, JointLimits, as_angles

__all__ = [
    "CLOSURE_ANGLE_TOLERANCE",
    "CLOSURE_POSITION_TOLERANCE",
    "DEFAULT_ANGLES",
    "INCH",
    "PAPER_CONVENTION",
    "SUPERBOT",
    "SUPERBOT_METRES",
    "Body",
    "Box",
    "Closure",
    "Convention",
    "Face",
    "FaceSpec",
    "Geometry",
    "Joint",
    "JointAngles",
    "JointLimits",
    "JointSpec",
    "KinematicsError",
    "Transform",
    "as_angles",
    "body_transforms",
    "chain_frames",
    "face_transform",
    "joint_chain",
    "loop_closure",
    "mate",
    "module_transform",
    "rotation",
    "rotation_angle",
    "transform",
]
