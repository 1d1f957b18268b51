"""A SuperBot module as a pybullet multibody, and a closed loop of them, from kinematics geometry.

Every dimension, axis and face frame comes from `sim.layout.ModuleLayout`, which is read off
the kinematics layer's geometry object (never a second copy of the dimensions); `sim.urdf`
writes it as URDF, which pybullet loads. A module is one multibody of four links in series,
the joint order of the kinematics layer:

    FRONT block --pitch-- front bracket --roll-- back bracket --yaw-- BACK block

The two blocks carry the connector faces and collide, with the ground, with other modules and
with each other (self-collision is on); the brackets carry the motors and frame, are drawn
but have no collision shape. Joints are position-controlled with a torque limit and a speed
limit (`ModuleParams`) and stop at SuperBot's joint limits (`kinematics.superbot.JointLimits`),
which pybullet enforces and reports (``getJointInfo``).

What is published about SuperBot, and what is a guess here (`ModuleParams`):

- Dimensions: {length, width, height} = {2k, k, k}, k = 6 in (the paper, Section 2: used,
  through `kinematics.superbot.SUPERBOT_METRES`).
- Joint strength: "its ability to load two neighboring modules in each degree of freedom"
  (the paper, Section 2): the torque default is derived from it.
- Speed of the loop: about 0.35 m/s for the 6-module hardware loop (the paper, Section 7.1,
  citing Shen, Chiu, Rubenstein and Salemi, "Rolling and climbing by the multifunctional
  SuperBot reconfigurable robotic system", STAIF 2008): a result to compare with, not a
  parameter.
- Shen, Krivokon, Chiu, Everist, Rubenstein and Venkatesh, "Multimode locomotion for
  reconfigurable robots", Autonomous Robots 20(2):165-177, 2006 (abstract): a single module
  travels up to 500 m on its batteries; in simulation, modules move "at speeds of up to
  1.0 m/s on flat terrain using less than 6 W per module" and climb slopes of 40 degrees or
  more. No module mass, joint torque or joint speed is given there.
- Salemi, Moll and Shen, "SUPERBOT: A deployable, multi-functional, and modular
  self-reconfigurable robotic system", IROS 2006 (the paper's reference 4): its text was not
  found in the sources searched, so no mass, torque or speed from it is used.
- Mass, mass split, joint torque and speed, friction: not found published; guesses, labelled
  in `ModuleParams`.

A `Loop` is ``n`` modules docked BACK (module i) to FRONT (module i+1 mod n), placed from the
forward-kinematics pose of the loop, standing on module 0 or a docked side, or lying flat on
the modules' LEFT or RIGHT faces (`sim.layout.Stance`). `Loop.dock_aligned` docks any other
pair of faces that meet, so messages cross every docked face (`Loop.neighbour`).
"""

from __future__ import annotations

import numpy as np
import pybullet as pb

from protocol.topology import End, Port
from sim.accelerometer import Accelerometer
from sim.connectors import (
    Connector,
    DockTolerance,
    Face,
    Wiring,
    alignment,
    dock,
    dock_if_aligned,
)
from sim.layout import ModuleLayout, Stance, superbot_layout
from sim.params import ModuleParams
from sim.urdf import urdf_file
from sim.world import BASE_LINK, Pose, Vec3, World

__all__ = ["Loop", "ModuleParams", "SuperBotModule", "build_loop"]

_COLOURS = ((0.93, 0.55, 0.20, 1.0), (0.16, 0.45, 0.70, 1.0))


class SuperBotModule:
    """One simulated module: a four-link multibody with three motors and six faces."""

    def __init__(
        self,
        world: World,
        pose: Pose,
        *,
        layout: ModuleLayout,
        params: ModuleParams,
        colour: tuple[float, float, float, float] = _COLOURS[0],
    ) -> None:
        self.world, self.layout, self.params = world, layout, params
        self.body = self._create(pose, colour)
        self.faces: dict[Port, Face] = {
            port: Face(self.body, f.link, f.position, f.orientation)
            for port, f in layout.faces.items()
        }
        self.joint_indices = (0, 1, 2)

    def _create(self, pose: Pose, colour: tuple[float, float, float, float]) -> int:
        """Load the module's URDF (`sim.urdf`) and set what the file cannot say."""
        cid, p = self.world.client, self.params
        flags = (
            pb.URDF_USE_INERTIA_FROM_FILE
            | pb.URDF_USE_SELF_COLLISION
            | pb.URDF_USE_SELF_COLLISION_EXCLUDE_PARENT
            | pb.URDF_MAINTAIN_LINK_ORDER
        )
        body = int(
            pb.loadURDF(
                urdf_file(self.layout, p),
                basePosition=pose.position,
                baseOrientation=pose.orientation,
                flags=flags,
                physicsClientId=cid,
            )
        )
        for link in (BASE_LINK, 0, 1, 2):
            # One setting per call: a call that also sets damping drops lateralFriction.
            pb.changeDynamics(
                body, link, linearDamping=0.0, angularDamping=0.0, physicsClientId=cid
            )
            pb.changeDynamics(body, link, lateralFriction=p.friction, physicsClientId=cid)
        for link in (BASE_LINK, 2):  # the blocks wear the module's colour
            pb.changeVisualShape(body, link, rgbaColor=colour, physicsClientId=cid)
        return body

    # -- joints in the paper's convention (degrees, default {0, 90, 0}) ------------------------
    def reset_joints(self, angles: tuple[float, float, float]) -> None:
        """Put the joints at ``(pitch, roll, yaw)`` degrees at once (for assembly)."""
        for index, q in zip(self.joint_indices, self.layout.to_joint(angles), strict=True):
            pb.resetJointState(self.body, index, q, physicsClientId=self.world.client)

    def drive(self, angles: tuple[float, float, float]) -> None:
        """Servo the joints towards ``(pitch, roll, yaw)`` degrees within torque and speed."""
        p = self.params
        for index, q in zip(self.joint_indices, self.layout.to_joint(angles), strict=True):
            pb.setJointMotorControl2(
                self.body,
                index,
                pb.POSITION_CONTROL,
                targetPosition=q,
                force=p.torque,
                maxVelocity=p.speed,
                positionGain=p.position_gain,
                physicsClientId=self.world.client,
            )

    def joint_angles(self) -> tuple[float, float, float]:
        """The current ``(pitch, roll, yaw)`` in degrees, the paper's convention."""
        states = self.world.joint_states(self.body, self.joint_indices)
        return self.layout.from_joint(tuple(s.position for s in states))

    def joint_torques(self) -> tuple[float, float, float]:
        """The torque each motor applied in the last step, ``(pitch, roll, yaw)``, N m."""
        states = self.world.joint_states(self.body, self.joint_indices)
        out = [0.0, 0.0, 0.0]
        for joint, state in zip(self.layout.joints, states, strict=True):
            out[joint.joint] = state.torque
        return (out[0], out[1], out[2])

    def block_gap(self, distance: float = 0.05) -> float:
        """Closest distance between this module's FRONT and BACK blocks, m (< 0: overlap).

        ``distance`` is the largest gap looked for; beyond it, ``distance`` is returned.
        """
        points = pb.getClosestPoints(
            self.body, self.body, distance, BASE_LINK, 2, physicsClientId=self.world.client
        )
        return min((float(p[8]) for p in points), default=distance)

    # -- where it is ----------------------------------------------------------------------------
    def centre(self) -> Vec3:
        """Position of the module's middle (the roll joint: the back bracket's frame), world."""
        return self.world.pose(self.body, 1).position

    def sensor(
        self, *, noise_std: float = 0.0, seed: int = 0, tau: float = 0.0, dynamic: bool = True
    ) -> Accelerometer:
        """The module's accelerometer, on the link the layout says it is mounted on."""
        return Accelerometer(
            self.world,
            self.body,
            self.layout.sensor_link,
            noise_std=noise_std,
            rng=np.random.default_rng(seed),
            tau=tau,
            dynamic=dynamic,
        )


class Loop:
    """``n`` modules docked BACK of module i to FRONT of module (i + 1) mod n."""

    def __init__(self, world: World, modules: list[SuperBotModule], wiring: Wiring) -> None:
        self.world, self.modules, self.wiring = world, modules, wiring
        self.layout = modules[0].layout

    def __len__(self) -> int:
        return len(self.modules)

    def neighbour(self, end: End) -> End | None:
        """The docked port across from ``end`` right now, whatever the faces (for
        `sim.bridge.Bridge`): every connector in `Loop.wiring`, not only BACK-FRONT."""
        return self.wiring.neighbour(end)

    def connectors(self) -> list[Connector]:
        """The connectors: BACK of module i to FRONT of module i + 1 in order, then any
        docked since (`Loop.dock_aligned`)."""
        return self.wiring.connectors()

    def dock_aligned(self, tolerance: DockTolerance | None = None) -> list[tuple[End, End]]:
        """Dock every pair of free faces of two modules that are aligned right now.

        What SuperBot's connectors do when two faces meet (for example LEFT against RIGHT of
        modules lying side by side); returns the new pairs, in port order.
        """
        tolerance = tolerance or DockTolerance()
        made = []
        ends = [End(i, port) for i in range(len(self)) for port in Port]
        for x, a in enumerate(ends):
            for b in ends[x + 1 :]:
                if a.module == b.module or self.neighbour(a) or self.neighbour(b):
                    continue
                fa, fb = self.modules[a.module].faces[a.port], self.modules[b.module].faces[b.port]
                connector = dock_if_aligned(
                    self.world,
                    fa,
                    fb,
                    strength=self.modules[0].params.strength,
                    tolerance=tolerance,
                )
                if connector is not None:
                    self.wiring.add(a, b, connector)
                    made.append((a, b))
        return made

    def set_break_force(self, force: float | None) -> None:
        """Every connector breaks above ``force`` N from now on (``None``: never)."""
        for connector in self.connectors():
            connector.break_force = force

    def break_overloaded(self) -> list[tuple[End, End]]:
        """Undock every connector whose load exceeded its break force in the last step;
        returns the pairs of ends that broke."""
        broken = []
        for a, b, connector in self.wiring.pairs():
            if connector.check_break():
                broken.append((a, b))
        return broken

    def closure_error(self) -> float:
        """The largest distance between two docked faces right now, m."""
        docked = [c for c in self.connectors() if c.docked]
        return max((alignment(self.world, c.a, c.b).distance for c in docked), default=0.0)

    def centre(self) -> Vec3:
        """Mean of the module centres, world frame."""
        x, y, z = np.mean([m.centre() for m in self.modules], axis=0)
        return (float(x), float(y), float(z))

    def slip(self) -> tuple[float, float]:
        """Mean horizontal speed of the loop's material at its ground contacts, weighted by
        normal force (m/s; 0 for rolling without slip), and the total normal force (N)."""
        contacts = [c for m in self.modules for c in self.world.ground_contacts(m.body)]
        load = sum(c.normal_force for c in contacts)
        if load <= 0.0:
            return 0.0, 0.0
        return sum(c.slip * c.normal_force for c in contacts) / load, load

    def drive(self, angles: list[tuple[float, float, float]]) -> None:
        """Servo every module to its ``(pitch, roll, yaw)``."""
        for module, a in zip(self.modules, angles, strict=True):
            module.drive(a)


def build_loop(
    world: World,
    n: int,
    *,
    angles: list[tuple[float, float, float]] | None = None,
    params: ModuleParams | None = None,
    layout: ModuleLayout | None = None,
    on: Stance = "module",
) -> Loop:
    """Assemble a loop of ``n`` modules at ``angles`` (default: the regular polygon).

    Module poses come from the kinematics layer's loop forward kinematics; the loop stands
    in the world x-z plane (it rolls along x) on module 0 or a side (``on``). Each BACK-FRONT
    pair is docked where it lies; `Loop.closure_error` reports how far apart they are.
    """
    layout = layout or superbot_layout()
    params = params or ModuleParams()
    angles = angles or [layout.regular_angles(n)] * n
    poses = layout.standing_loop_poses(angles, on=on)
    modules = []
    for i, pose in enumerate(poses):
        module = SuperBotModule(world, pose, layout=layout, params=params, colour=_COLOURS[i % 2])
        module.reset_joints(angles[i])
        module.drive(angles[i])
        modules.append(module)
    wiring = Wiring()
    for i in range(n):
        back, front = modules[i], modules[(i + 1) % n]
        connector = dock(
            world,
            back.faces[Port.BACK],
            front.faces[Port.FRONT],
            strength=params.strength,
            tolerance=None,
        )
        wiring.add(End(i, Port.BACK), End((i + 1) % n, Port.FRONT), connector)
    return Loop(world, modules, wiring)
