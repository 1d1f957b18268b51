"""Fast forward kinematics of a loop pose: body frames, closure residual, Jacobian, projection.

The recovery plans (`kinematics.recovery_plan`) are checked and searched over many thousands
of loop poses, so this module computes the same forward kinematics as
`kinematics.superbot.chain_frames` (the tests hold the two equal) with the per-module
constants precomputed and the rotations vectorised. A pose is an ``(n, 3)`` array of
{pitch, roll, yaw} in degrees, module ``i`` docked BACK to FRONT of module ``i + 1`` and
module ``n - 1`` to module 0 (`kinematics.superbot.loop_closure`).

The closure residual of a pose is the 6-vector (end position / k, rotation vector of the end
frame in radians): zero exactly when the loop closes. Its Jacobian column for a joint is the
joint's twist seen at the end point, ``(omega x (p_end - o) / k, omega)`` per radian, exact
for the position and exact for the rotation at closure. `project_closed` moves a pose onto
the closed poses by Newton steps of least norm (Gauss-Newton with the pseudo-inverse),
keeping the joints inside their limits.

Examples
--------
>>> import numpy as np
>>> model = LoopModel.of(6)
>>> hexagon = np.array([[30.0, 90.0, 30.0]] * 6)
>>> float(np.abs(model.residual(hexagon)).max()) < 1e-12
True
>>> nudged = hexagon.copy()
>>> nudged[0, 0] += 3.0
>>> q = project_closed(model, nudged)
>>> bool(model.is_closed(q)), bool(np.abs(q - hexagon).max() < 5)
(True, True)
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from kinematics.errors import KinematicsError
from kinematics.frames import mate, transform
from kinematics.superbot import (
    CLOSURE_ANGLE_TOLERANCE,
    CLOSURE_POSITION_TOLERANCE,
    PAPER_CONVENTION,
    SUPERBOT,
    Convention,
    Face,
    Geometry,
    joint_chain,
)

__all__ = [
    "NEWTON_ITERATIONS",
    "POLISH_STEPS",
    "LoopModel",
    "Pose",
    "as_pose",
    "project_closed",
    "rotation_vector",
]

Pose = npt.NDArray[np.float64]
"""An ``(n, 3)`` array of joint angles {pitch, roll, yaw} in degrees, module by module."""

NEWTON_ITERATIONS = 60
"""Most Newton steps `project_closed` takes before it gives up."""
POLISH_STEPS = 3
"""Newton steps `project_closed` takes once closed, so that rounding (a plan read back, its
hopCounts shifted) cannot reopen the loop beyond the tolerance."""


def as_pose(angles: Sequence[Sequence[float]] | Pose) -> Pose:
    """``angles`` as a float ``(n, 3)`` array (a copy), or `KinematicsError`."""
    pose = np.array(angles, dtype=np.float64)
    if pose.ndim != 2 or pose.shape[1] != 3 or len(pose) == 0:
        raise KinematicsError(f"a pose is one (pitch, roll, yaw) per module, got {pose.shape}")
    if not np.all(np.isfinite(pose)):
        raise KinematicsError("a pose has angles that are not finite numbers")
    return pose


def rotation_vector(turn: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """The rotation vector (axis times angle, radians) of a 3 x 3 rotation.

    >>> from kinematics.frames import rotation
    >>> rotation_vector(rotation((0, 0, 1), 90)).round(6).tolist()
    [0.0, 0.0, 1.570796]
    """
    skew = np.array([turn[2, 1] - turn[1, 2], turn[0, 2] - turn[2, 0], turn[1, 0] - turn[0, 1]])
    sine = float(np.linalg.norm(skew)) / 2
    cosine = (float(np.trace(turn)) - 1) / 2
    angle = math.atan2(sine, cosine)
    if sine < 1e-9:
        if cosine > 0:
            return np.asarray(skew / 2, dtype=np.float64)  # tiny angle: axis x angle, first order
        # a half turn: the axis from the symmetric part
        sym = (turn + np.eye(3)) / 2
        axis = sym[int(np.argmax(np.diag(sym)))]
        return np.asarray(axis / np.linalg.norm(axis) * math.pi, dtype=np.float64)
    return np.asarray(skew / (2 * sine) * angle, dtype=np.float64)


def _rotations(axis: npt.NDArray[np.float64], degrees: npt.NDArray[np.float64]) -> Pose:
    """Rotations (m, 3, 3) about one unit ``axis`` by each of ``degrees`` (Rodrigues)."""
    t = np.radians(degrees)
    sine, cosine = np.sin(t), np.cos(t)
    cross = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    out: Pose = (
        np.eye(3)[None] + sine[:, None, None] * cross + (1 - cosine)[:, None, None] * cross @ cross
    )
    return out


@dataclass(frozen=True)
class LoopModel:
    """The constants of forward kinematics for a loop of ``n`` modules.

    Build it with `LoopModel.of`; it is cached per (n, geometry, convention).
    """

    n: int
    geometry: Geometry
    convention: Convention

    @classmethod
    def of(
        cls,
        n: int,
        geometry: Geometry = SUPERBOT,
        convention: Convention = PAPER_CONVENTION,
    ) -> LoopModel:
        """The model of an ``n``-module loop (cached)."""
        return _model(int(n), geometry, convention)

    @functools.cached_property
    def _constants(self) -> tuple[Pose, ...]:
        chain = joint_chain(self.geometry, self.convention)
        g, c = self.geometry, self.convention
        first = transform(origin=(g.offset, 0.0, 0.0))
        back = g.face(Face.BACK).pose
        front = transform(origin=(g.offset, 0.0, 0.0)) @ g.face(Face.FRONT).pose
        tail = back @ mate(np.eye(4), twist=c.docking_twist) @ np.linalg.inv(front)
        origins = np.array([s.origin for s in chain])
        axes = np.array([s.axis for s in chain])
        zeros = np.array([s.zero for s in chain])
        order = np.array([int(s.joint) for s in chain])
        return (first, tail, origins, axes, zeros, order.astype(np.float64))

    def body_frames(self, pose: Pose) -> npt.NDArray[np.float64]:
        """Frames of every body, ``(n, 4, 4, 4)``: module, body (`Body` order), 4 x 4.

        In module 0's frame; the same as `kinematics.superbot.body_transforms` placed by
        `kinematics.superbot.chain_frames`.
        """
        return self._chain(pose)[0]

    def module_frames(self, pose: Pose) -> npt.NDArray[np.float64]:
        """Module frames ``(n + 1, 4, 4)``, the last one where module 0 should be."""
        return self._chain(pose)[1]

    @functools.cached_property
    def _memo(self) -> dict[bytes, tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]]:
        return {}

    def _chain(self, pose: Pose) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Body and module frames of ``pose``; the last pose's are kept (the checks ask for
        the frames of one pose many times in a row). Read-only arrays."""
        key = np.ascontiguousarray(pose, dtype=np.float64).tobytes()
        memo = self._memo
        if key in memo:
            return memo[key]
        frames = self._compute_chain(pose)
        for array in frames:
            array.flags.writeable = False
        memo.clear()
        memo[key] = frames
        return frames

    def _compute_chain(self, pose: Pose) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        if pose.shape != (self.n, 3):
            raise KinematicsError(
                f"a {self.n}-module pose needs shape ({self.n}, 3), got {pose.shape}"
            )
        first, tail, origins, axes, zeros, order = self._constants
        turns = [_rotations(axes[j], pose[:, int(order[j])] - zeros[j]) for j in range(3)]
        bodies = np.empty((self.n, 4, 4, 4))
        modules = np.empty((self.n + 1, 4, 4))
        modules[0] = np.eye(4)
        for i in range(self.n):
            frame = modules[i] @ first
            bodies[i, 0] = frame
            for j in range(3):  # child = parent moved by the joint's origin, then turned
                moved = np.empty((4, 4))
                moved[3] = (0.0, 0.0, 0.0, 1.0)
                moved[:3, 3] = frame[:3, 3] + frame[:3, :3] @ origins[j]
                moved[:3, :3] = frame[:3, :3] @ turns[j][i]
                frame = moved
                bodies[i, j + 1] = frame
            modules[i + 1] = frame @ tail
        return bodies, modules

    def joint_axes(self, pose: Pose) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Each joint's unit axis and a point on it, in module 0's frame, ``(3n, 3)`` each,
        in chain order (module by module, FRONT to BACK: `Convention.joint_order`)."""
        bodies = self.body_frames(pose)
        _, _, _, axes, _, _ = self._constants
        child = bodies[:, 1:]  # the child body of each joint sits on the joint's axis
        omega = np.einsum("mjab,jb->mja", child[..., :3, :3], axes).reshape(-1, 3)
        points = child[..., :3, 3].reshape(-1, 3)
        return omega, points

    def joint_columns(self) -> npt.NDArray[np.int64]:
        """For each joint in chain order, its column (0 pitch, 1 roll, 2 yaw) in a pose row."""
        order = self._constants[5].astype(np.int64)
        return np.tile(order, self.n)

    def residual(self, pose: Pose) -> npt.NDArray[np.float64]:
        """The closure residual (end position / k, end rotation vector in radians), 6 values."""
        end = self.module_frames(pose)[-1]
        return np.concatenate([end[:3, 3] / self.geometry.k, rotation_vector(end[:3, :3])])

    def gap(self, pose: Pose) -> tuple[float, float]:
        """How far the loop is from closed: (position in units of k, angle in degrees)."""
        r = self.residual(pose)
        return float(np.linalg.norm(r[:3])), math.degrees(float(np.linalg.norm(r[3:])))

    def is_closed(self, pose: Pose) -> bool:
        """Closed within the tolerances of `kinematics.superbot.Closure.is_closed`."""
        position, angle = self.gap(pose)
        return position <= CLOSURE_POSITION_TOLERANCE and angle <= CLOSURE_ANGLE_TOLERANCE

    def jacobian(self, pose: Pose) -> npt.NDArray[np.float64]:
        """d residual / d angle (per degree), ``(6, 3n)``, columns in pose order (row-major)."""
        omega, points = self.joint_axes(pose)
        end_frame = self.module_frames(pose)[-1]
        end = end_frame[:3, 3]
        linear = np.cross(omega, end - points) / self.geometry.k
        angular = _inverse_left_jacobian(rotation_vector(end_frame[:3, :3])) @ omega.T
        chain = np.vstack([linear.T, angular]) * (math.pi / 180)
        out = np.empty_like(chain)
        columns = self.joint_columns() + 3 * np.repeat(np.arange(self.n), 3)
        out[:, columns] = chain
        return np.asarray(out, dtype=np.float64)

    def limits(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Lower and upper joint limits as ``(n, 3)`` arrays."""
        lim = self.geometry.limits
        low = np.array([lim.pitch[0], lim.roll[0], lim.yaw[0]])
        high = np.array([lim.pitch[1], lim.roll[1], lim.yaw[1]])
        return np.tile(low, (self.n, 1)), np.tile(high, (self.n, 1))


def _inverse_left_jacobian(phi: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """The inverse left Jacobian of SO(3) at rotation vector ``phi``: d phi = J^-1 delta for a
    small rotation delta applied on the left."""
    theta = float(np.linalg.norm(phi))
    cross = np.array([[0.0, -phi[2], phi[1]], [phi[2], 0.0, -phi[0]], [-phi[1], phi[0], 0.0]])
    if theta < 1e-6:
        return np.asarray(np.eye(3) - cross / 2 + cross @ cross / 12, dtype=np.float64)
    theta = min(theta, math.pi - 1e-6)  # the half turn is singular; the step still descends
    coeff = 1 / theta**2 - (1 + math.cos(theta)) / (2 * theta * math.sin(theta))
    return np.asarray(np.eye(3) - cross / 2 + coeff * cross @ cross, dtype=np.float64)


@functools.cache
def _model(n: int, geometry: Geometry, convention: Convention) -> LoopModel:
    if n < 1:
        raise KinematicsError(f"a loop needs at least 1 module, got {n}")
    return LoopModel(n, geometry, convention)


def project_closed(
    model: LoopModel,
    pose: Pose,
    *,
    free: npt.NDArray[np.bool_] | None = None,
    iterations: int = NEWTON_ITERATIONS,
    damping: float = 0.0,
) -> Pose:
    """The closed pose reached from ``pose`` by least-norm Newton steps within the limits.

    Only the joints marked in ``free`` (``(n, 3)`` booleans, default all) move; a joint at a
    limit is held there while the step would push it further. ``damping`` > 0 adds a
    Levenberg-Marquardt term (``damping * |residual|^2``), slower but surer far from closure.
    Raises `KinematicsError` when the steps do not close the loop within the tolerances of
    `LoopModel.is_closed`.
    """
    low, high = model.limits()
    q = np.clip(as_pose(pose), low, high)
    movable = np.ones(q.size, dtype=bool) if free is None else np.asarray(free, dtype=bool).ravel()
    polish = POLISH_STEPS
    for _ in range(iterations):
        if model.is_closed(q):
            if polish == 0 or float(np.abs(model.residual(q)).max()) < 1e-14:
                return q
            polish -= 1  # a few more steps: closed well inside the tolerance, not at its edge
        r = model.residual(q)
        jac = model.jacobian(q)
        flat, lo, hi = q.ravel(), low.ravel(), high.ravel()
        active = movable.copy()
        step = np.zeros(q.size)
        for _ in range(3):  # drop the joints a step would push beyond a limit they are at
            if not active.any():
                break
            sub = jac[:, active]
            mu = 1e-12 + damping * float(r @ r)  # Levenberg-Marquardt, vanishing at closure
            step = np.zeros(q.size)
            step[active] = sub.T @ np.linalg.solve(sub @ sub.T + mu * np.eye(6), -r)
            blocked = active & (((flat <= lo) & (step < 0)) | ((flat >= hi) & (step > 0)))
            if not blocked.any():
                break
            active &= ~blocked
        scale = min(1.0, 20.0 / max(float(np.abs(step).max()), 1e-300))  # at most 20 deg a step
        q = np.clip(flat + scale * step, lo, hi).reshape(q.shape)
    position, angle = model.gap(q)
    raise KinematicsError(
        f"could not close the loop: still open by {position:.3g} k and {angle:.3g} deg"
    )
