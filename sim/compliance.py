"""Compliant connectors: each docking as a stated spring and damper instead of a rigid weld.

`sim.connectors.dock` joins two faces with a pybullet fixed constraint: rigid up to its
strength (500 N), 0.3 mm of closure error while a loop rolls. A twist opens a rigid loop
(`kinematics.turning`), so how much the connectors give is a parameter of turning. Here it is
explicit: `ConnectorSprings` removes the fixed constraint of each connector of a loop and,
before every physics step, pulls the two faces together with

    F = -k d - c d',          tau = -k_r phi - c_r phi',

``d`` the distance between the face centres (m), ``phi`` the rotation vector from the
mating frame to the other face (rad), applied equal and opposite at the faces' midpoint.
The docked links still do not collide with each other, and messages still cross (the
`sim.connectors.Connector` stays in the wiring; its ``load`` reads the spring).

Where the numbers come from: no stiffness of SuperBot's connectors (the SINGO connector,
the paper's reference 7) was found published. `Stiffness.SOFT` is the stiffest pair the
explicit 240 Hz step integrates on 1 kg modules (found by trial: 5,000 N/m and 50 N m/rad
hold a rolling loop, 20,000 N/m and 200 N m/rad diverge within a second), with damping
about critical for a 0.35 kg block; `SOFTER` is a quarter of that stiffness. Both are
compliances to measure turning against (a guess, labelled), not measurements.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pybullet as pb

from sim.connectors import Connector, _mate_frame
from sim.model import Loop
from sim.params import COMPLIANCES, SOFT, SOFTER, Stiffness
from sim.world import Quat

__all__ = ["COMPLIANCES", "SOFT", "SOFTER", "ConnectorSprings", "Stiffness", "rotation_vectors"]

FloatArray = npt.NDArray[np.float64]
BREAK_LEVER = 0.038
"""m: a spring's torque counts as a load over this lever, as `sim.connectors.Connector`'s."""


def _matrix(q: Quat) -> FloatArray:
    return np.reshape(np.asarray(pb.getMatrixFromQuaternion(q), dtype=float), (3, 3))


@dataclass(eq=False)
class _Spring:
    connector: Connector
    mate_position: FloatArray
    mate_rotation: FloatArray
    face_position: FloatArray
    face_rotation: FloatArray


class ConnectorSprings:
    """Replaces every docked connector of ``loop`` by a spring of ``stiffness``.

    Call `apply` before every physics step (`sim.scenarios.engine.Engine.before_step`).
    ``peak_force``, ``peak_gap`` and ``peak_twist`` are the largest spring force (N), face
    gap (m) and twist (degrees) seen.
    """

    def __init__(self, loop: Loop, stiffness: Stiffness) -> None:
        self.loop, self.stiffness = loop, stiffness
        self.client = loop.world.client
        self.springs: list[_Spring] = []
        for connector in loop.connectors():
            if connector.constraint is None:
                continue
            position, orientation = _mate_frame(connector.a, connector.quarter_turns)
            pb.removeConstraint(connector.constraint, physicsClientId=self.client)
            connector.constraint = -1  # docked, but no constraint: `load` must not ask pybullet
            self.springs.append(
                _Spring(
                    connector,
                    np.asarray(position, dtype=float),
                    _matrix(orientation),
                    np.asarray(connector.b.position, dtype=float),
                    _matrix(connector.b.orientation),
                )
            )
        self._mate_positions = np.array([s.mate_position for s in self.springs]).reshape(-1, 3)
        self._face_positions = np.array([s.face_position for s in self.springs]).reshape(-1, 3)
        self._mate_rotations = np.array([s.mate_rotation for s in self.springs]).reshape(-1, 3, 3)
        self._face_rotations = np.array([s.face_rotation for s in self.springs]).reshape(-1, 3, 3)
        self.loads = [0.0] * len(self.springs)
        self.peak_force = self.peak_gap = self.peak_twist = 0.0

    def _link(self, body: int, link: int) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        cid = self.client
        if link == -1:
            p, q = pb.getBasePositionAndOrientation(body, physicsClientId=cid)
            v, w = pb.getBaseVelocity(body, physicsClientId=cid)
        else:
            s = pb.getLinkState(
                body, link, computeLinkVelocity=1, computeForwardKinematics=1, physicsClientId=cid
            )
            p, q, v, w = s[0], s[1], s[6], s[7]
        rotation = np.reshape(pb.getMatrixFromQuaternion(q), (3, 3))
        return np.asarray(p), rotation, np.asarray(v), np.asarray(w)

    def apply(self) -> None:
        """Apply every spring's force and torque for the next physics step (batched over
        the springs: per-spring numpy calls cost more than the physics step)."""
        if not self.springs:
            return
        k, cid = self.stiffness, self.client
        ends = [self._link(s.connector.a.body, s.connector.a.link) for s in self.springs]
        ends += [self._link(s.connector.b.body, s.connector.b.link) for s in self.springs]
        n = len(self.springs)
        p, r, v, w = (np.array([e[j] for e in ends]) for j in range(4))
        xa = p[:n] + np.einsum("nij,nj->ni", r[:n], self._mate_positions)
        xb = p[n:] + np.einsum("nij,nj->ni", r[n:], self._face_positions)
        gap = xb - xa
        rate = (v[n:] + np.cross(w[n:], xb - p[n:])) - (v[:n] + np.cross(w[:n], xa - p[:n]))
        mate = np.einsum("nij,njk->nik", r[:n], self._mate_rotations)
        face = np.einsum("nij,njk->nik", r[n:], self._face_rotations)
        phi = rotation_vectors(np.einsum("nij,nkj->nik", face, mate))
        force = -k.linear * gap - k.linear_damping * rate
        torque = -k.angular * phi - k.angular_damping * (w[n:] - w[:n])
        mid = (xa + xb) / 2
        for i, spring in enumerate(self.springs):
            a, b = spring.connector.a, spring.connector.b
            at = mid[i].tolist()
            for body, link, sign in ((b.body, b.link, 1.0), (a.body, a.link, -1.0)):
                pb.applyExternalForce(
                    body, link, (sign * force[i]).tolist(), at, pb.WORLD_FRAME, physicsClientId=cid
                )
                pb.applyExternalTorque(
                    body, link, (sign * torque[i]).tolist(), pb.WORLD_FRAME, physicsClientId=cid
                )
        f, t = np.linalg.norm(force, axis=1), np.linalg.norm(torque, axis=1)
        self.loads = (f + t / BREAK_LEVER).tolist()
        self.peak_force = max(self.peak_force, float(f.max()))
        self.peak_gap = max(self.peak_gap, float(np.linalg.norm(gap, axis=1).max()))
        self.peak_twist = max(
            self.peak_twist, math.degrees(float(np.linalg.norm(phi, axis=1).max()))
        )


def rotation_vectors(matrices: FloatArray) -> FloatArray:
    """The rotation vectors (axis times angle, rad) of a stack of rotation matrices.

    >>> m = np.array([[[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]])
    >>> np.round(rotation_vectors(m), 6).tolist()
    [[0.0, 0.0, 1.570796]]
    """
    cos = np.clip((np.trace(matrices, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0)
    angle = np.arccos(cos)
    skew = np.stack(
        [
            matrices[:, 2, 1] - matrices[:, 1, 2],
            matrices[:, 0, 2] - matrices[:, 2, 0],
            matrices[:, 1, 0] - matrices[:, 0, 1],
        ],
        axis=1,
    )
    sin = np.sin(angle)
    scale = np.where(angle < 1e-6, 0.5, angle / (2.0 * np.where(sin == 0, 1.0, sin)))
    return np.asarray(skew * scale[:, None], dtype=float)
