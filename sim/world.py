"""One pybullet world per instance: an explicit client, a fixed time step, the ground plane.

Every pybullet call made through a `World` names its own ``physicsClientId``; the global
client is never used, so worlds run side by side and close cleanly. The solver settings are
the ones measured for closed loops of modules (``shared/notes/pybullet.md``): 1/240 s steps,
50 solver iterations, global ERP 0.8, ``deterministicOverlappingPairs=1``. A world rebuilt
from scratch with the same inputs gives the same trajectory (`sim.scenarios.roll` tests it).

pybullet's results are wrapped once here, in NamedTuples (`Pose`, `BodyState`), so the rest
of the package never unpacks pybullet tuples by position.

Examples
--------
>>> with World() as world:
...     box = world.add_box(half_extents=(0.1, 0.1, 0.1), mass=1.0, position=(0, 0, 0.5))
...     world.step(240)
...     round(world.state(box).pose.position[2], 2), round(world.time, 3)
(0.1, 1.0)
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from types import TracebackType
from typing import NamedTuple

import numpy as np
import pybullet as pb
import pybullet_data

from protocol.guard import checkpoint
from sim.params import PhysicsSettings
from sim.poses import Pose, Quat, Vec3

__all__ = [
    "BASE_LINK",
    "BodyState",
    "GroundContact",
    "JointState",
    "PhysicsSettings",
    "Pose",
    "Quat",
    "Vec3",
    "World",
    "rotation_matrix",
]

BASE_LINK = -1
"""Link index of a body's base in pybullet."""


class BodyState(NamedTuple):
    """Pose and velocities of a link's centre of mass, in the world frame."""

    pose: Pose
    linear_velocity: Vec3
    angular_velocity: Vec3


class GroundContact(NamedTuple):
    """One contact point of a body with the ground right now."""

    link: int
    position: Vec3
    """On the body, world frame, m."""
    normal_force: float
    """N."""
    slip: float
    """Horizontal speed of the body's material at the point, m/s (0 when it rolls)."""


class JointState(NamedTuple):
    """One joint right now: angle (rad), speed (rad/s) and the torque its motor applied (N m)."""

    position: float
    velocity: float
    torque: float


def rotation_matrix(orientation: Quat) -> np.ndarray:
    """The 3x3 rotation matrix of a quaternion (columns: the frame's axes in world coordinates).

    Built with ``getMatrixFromQuaternion``, never from Euler angles (which break lying flat).

    >>> rotation_matrix((0.0, 0.0, 0.7071067811865476, 0.7071067811865476)).round(6)
    array([[ 0., -1.,  0.],
           [ 1.,  0.,  0.],
           [ 0.,  0.,  1.]])
    """
    matrix = np.array(pb.getMatrixFromQuaternion(orientation), dtype=np.float64)
    return np.asarray(matrix.reshape(3, 3) + 0.0, dtype=np.float64)


def _vec3(values: Sequence[float]) -> Vec3:
    return (float(values[0]), float(values[1]), float(values[2]))


def _quat(values: Sequence[float]) -> Quat:
    return (float(values[0]), float(values[1]), float(values[2]), float(values[3]))


class World:
    """A pybullet world with its own client: ground plane, fixed step, simulated time.

    Parameters
    ----------
    settings : PhysicsSettings
        Engine parameters (defaults: the measured ones).
    gui : bool
        Open pybullet's GUI window instead of the headless DIRECT client.
    """

    def __init__(self, settings: PhysicsSettings | None = None, *, gui: bool = False) -> None:
        self.settings = settings or PhysicsSettings()
        self.gui = gui
        self.client: int = pb.connect(pb.GUI if gui else pb.DIRECT)
        if self.client < 0:
            raise RuntimeError("pybullet could not start a physics client")
        self.steps = 0
        self._configure()
        self.ground = self._add_ground()

    # -- set-up ---------------------------------------------------------------------------------
    def _configure(self) -> None:
        s, cid = self.settings, self.client
        pb.resetSimulation(physicsClientId=cid)
        pb.setPhysicsEngineParameter(
            fixedTimeStep=s.time_step,
            numSolverIterations=s.solver_iterations,
            numSubSteps=s.sub_steps,
            erp=s.erp,
            deterministicOverlappingPairs=1,
            physicsClientId=cid,
        )
        pb.setGravity(0.0, 0.0, -s.gravity, physicsClientId=cid)
        if self.gui:
            pb.configureDebugVisualizer(pb.COV_ENABLE_GUI, 0, physicsClientId=cid)

    def _add_ground(self) -> int:
        """pybullet_data's checkered plane (the squares make rolling visible in a video)."""
        cid = self.client
        ground = int(
            pb.loadURDF(str(Path(pybullet_data.getDataPath()) / "plane.urdf"), physicsClientId=cid)
        )
        pb.changeDynamics(
            ground, BASE_LINK, lateralFriction=self.settings.ground_friction, physicsClientId=cid
        )
        return ground

    def add_box(
        self,
        *,
        half_extents: Vec3,
        mass: float,
        position: Vec3,
        orientation: Quat = (0.0, 0.0, 0.0, 1.0),
        rgba: tuple[float, float, float, float] = (0.3, 0.5, 0.7, 1.0),
    ) -> int:
        """A free rigid box (for tests and baselines); returns its body id."""
        cid = self.client
        shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half_extents, physicsClientId=cid)
        visual = pb.createVisualShape(
            pb.GEOM_BOX, halfExtents=half_extents, rgbaColor=rgba, physicsClientId=cid
        )
        body = int(
            pb.createMultiBody(
                baseMass=mass,
                baseCollisionShapeIndex=shape,
                baseVisualShapeIndex=visual,
                basePosition=position,
                baseOrientation=orientation,
                physicsClientId=cid,
            )
        )
        pb.changeDynamics(
            body, BASE_LINK, linearDamping=0.0, angularDamping=0.0, physicsClientId=cid
        )
        return body

    # -- time -----------------------------------------------------------------------------------
    @property
    def time_step(self) -> float:
        """The fixed physics step, seconds."""
        return self.settings.time_step

    @property
    def time(self) -> float:
        """Simulated seconds since the world was built."""
        return self.steps * self.settings.time_step

    def step(self, count: int = 1) -> None:
        """Advance the physics by ``count`` fixed steps."""
        cid = self.client
        for _ in range(count):
            pb.stepSimulation(physicsClientId=cid)
        self.steps += count
        # Progress, and the budgets of the guard in force (`protocol.guard`: a no-op outside).
        checkpoint(round(self.time, 1), unit="simulated s")

    # -- state ----------------------------------------------------------------------------------
    def state(self, body: int, link: int = BASE_LINK) -> BodyState:
        """Pose and velocity of the centre of mass of ``link`` of ``body`` (-1: the base)."""
        cid = self.client
        if link == BASE_LINK:
            position, orientation = pb.getBasePositionAndOrientation(body, physicsClientId=cid)
            linear, angular = pb.getBaseVelocity(body, physicsClientId=cid)
        else:
            got = pb.getLinkState(
                body, link, computeLinkVelocity=1, computeForwardKinematics=1, physicsClientId=cid
            )
            position, orientation, linear, angular = got[0], got[1], got[6], got[7]
        return BodyState(Pose(_vec3(position), _quat(orientation)), _vec3(linear), _vec3(angular))

    def pose(self, body: int, link: int = BASE_LINK) -> Pose:
        """Pose of the centre of mass of ``link`` of ``body`` (-1: the base)."""
        if link == BASE_LINK:
            position, orientation = pb.getBasePositionAndOrientation(
                body, physicsClientId=self.client
            )
        else:
            got = pb.getLinkState(
                body, link, computeForwardKinematics=1, physicsClientId=self.client
            )
            position, orientation = got[0], got[1]
        return Pose(_vec3(position), _quat(orientation))

    def joint_states(self, body: int, joints: Sequence[int]) -> list[JointState]:
        """Angle, speed and applied motor torque of each of ``joints`` of ``body``."""
        got = pb.getJointStates(body, list(joints), physicsClientId=self.client)
        return [JointState(float(j[0]), float(j[1]), float(j[3])) for j in got]

    def apply_force(self, body: int, force: Vec3, link: int = BASE_LINK) -> None:
        """Push ``link`` of ``body`` at its centre of mass with ``force`` (N, world frame)
        during the next step only."""
        position = self.pose(body, link).position
        pb.applyExternalForce(
            body, link, force, position, pb.WORLD_FRAME, physicsClientId=self.client
        )

    def ground_contacts(self, body: int) -> list[GroundContact]:
        """Every contact point of ``body`` with the ground, with its normal force and slip."""
        points = pb.getContactPoints(bodyA=body, bodyB=self.ground, physicsClientId=self.client)
        states: dict[int, BodyState] = {}
        out = []
        for point in points:
            link = int(point[3])
            state = states.setdefault(link, self.state(body, link))
            where = _vec3(point[5])
            arm = np.subtract(where, state.pose.position)
            speed = np.asarray(state.linear_velocity) + np.cross(state.angular_velocity, arm)
            out.append(GroundContact(link, where, float(point[9]), float(np.hypot(*speed[:2]))))
        return out

    def contacts_with_ground(self, body: int) -> list[int]:
        """Link indices of ``body`` touching the ground (-1 is the base)."""
        points = pb.getContactPoints(bodyA=body, bodyB=self.ground, physicsClientId=self.client)
        return sorted({int(point[3]) for point in points})

    # -- lifetime -------------------------------------------------------------------------------
    def close(self) -> None:
        """Disconnect the client (idempotent)."""
        if self.client >= 0:
            pb.disconnect(physicsClientId=self.client)
            self.client = -1

    def __enter__(self) -> World:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            if getattr(self, "client", -1) >= 0 and pb.isConnected(physicsClientId=self.client):
                pb.disconnect(physicsClientId=self.client)
        except Exception:  # interpreter shutdown: nothing left to clean
            pass
