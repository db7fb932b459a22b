"""The arm's kinematics with Pinocchio: tool poses in the world frame and inverse kinematics to a pose
above a goal, tool pointing down.

The arm stands on a mount (``T_world_base``); Pinocchio's model is the URDF's, rooted at the base.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

from hair.errors import HairError, InvalidInputError
from hair.robot.ur5 import HOME_QPOS, TOOL_FRAME, pinocchio_model

__all__ = ["ArmKinematics", "IKError", "IKResult", "downward_rotation"]


class IKError(HairError):
    """No joint configuration reaches the pose within tolerance; the message gives the residual."""


class IKResult(NamedTuple):
    q: np.ndarray  # joint angles [rad], shape (6,)
    position_error_m: float
    rotation_error_rad: float
    iterations: int


def downward_rotation(heading: np.ndarray) -> np.ndarray:
    """Tool orientation pointing straight down (tool z = -world z), tool x along the horizontal
    ``heading`` (shape (3,)). Shape (3, 3)."""
    x = np.array([heading[0], heading[1], 0.0], dtype=float)
    n = np.linalg.norm(x)
    x = np.array([1.0, 0.0, 0.0]) if n < 1e-9 else x / n
    z = np.array([0.0, 0.0, -1.0])
    return np.column_stack([x, np.cross(z, x), z])


class ArmKinematics:
    """Forward and inverse kinematics of the UR5 on its mount.

    Args:
        T_world_base: The arm base's pose in the world frame, a 4x4 homogeneous matrix.
    """

    def __init__(self, T_world_base: np.ndarray | None = None) -> None:
        self.model = pinocchio_model()
        self.data = self.model.createData()
        self.frame = self.model.getFrameId(TOOL_FRAME)
        T = np.eye(4) if T_world_base is None else np.asarray(T_world_base, float)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise InvalidInputError(f"T_world_base must be a finite 4x4 matrix, got shape {T.shape}")
        self.T_world_base = pin.SE3(T[:3, :3], T[:3, 3])
        self.lower = self.model.lowerPositionLimit.copy()
        self.upper = self.model.upperPositionLimit.copy()

    def tool_pose(self, q: np.ndarray) -> pin.SE3:
        """Pose of tool0 in the world frame for joint angles q (shape (6,))."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, float))
        return self.T_world_base * self.data.oMf[self.frame]

    def _solve(self, target_base: pin.SE3, q0: np.ndarray, tol: float, max_iter: int) -> IKResult:
        """Damped least squares on the frame's log error (the CLIK scheme of Pinocchio's docs)."""
        q = np.clip(np.asarray(q0, float).copy(), self.lower, self.upper)
        damping = 1e-4  # keeps steps bounded near singular configurations (home is one for some targets)
        max_step = 0.3  # [rad] per iteration, so a step never jumps across the workspace
        for k in range(max_iter):
            pin.framesForwardKinematics(self.model, self.data, q)
            err_frame = self.data.oMf[self.frame].actInv(target_base)
            err = pin.log6(err_frame).vector  # in the tool frame
            pos_err, rot_err = float(np.linalg.norm(err[:3])), float(np.linalg.norm(err[3:]))
            if pos_err < tol and rot_err < 10 * tol:
                return IKResult(q, pos_err, rot_err, k)
            J = pin.computeFrameJacobian(self.model, self.data, q, self.frame, pin.LOCAL)
            J = -pin.Jlog6(err_frame.inverse()) @ J
            dq = -J.T @ np.linalg.solve(J @ J.T + damping * np.eye(6), err)
            big = float(np.abs(dq).max())
            if big > max_step:
                dq *= max_step / big
            q = np.clip(pin.integrate(self.model, q, dq), self.lower, self.upper)
        return IKResult(q, pos_err, rot_err, max_iter)

    def _nearest_turn(self, q: np.ndarray, ref: np.ndarray) -> np.ndarray:
        """The same pose with each joint turned by whole revolutions to lie nearest ``ref`` (the UR5's
        joints span two turns), so a move to it does not spin a joint needlessly."""
        near = ref + np.remainder(q - ref + np.pi, 2 * np.pi) - np.pi
        return np.where((near >= self.lower) & (near <= self.upper), near, q)

    def ik(self, position, rotation: np.ndarray, q0=None, tol: float = 1e-5, max_iter: int = 300,
           restarts: int = 8, seed: int = 0) -> IKResult:
        """Joint angles putting tool0 at ``position`` [m] with ``rotation`` (3x3), world frame.

        Solves from ``q0`` (default: home), from configurations near it and from seeded random ones, and
        returns the converged solution nearest ``q0`` (so the arm keeps its elbow-up, wrist-down branch
        instead of folding over). Raises IKError with the best residual if none converges to ``tol`` [m]
        (and 10 tol [rad]).
        """
        p = np.asarray(position, float)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise InvalidInputError(f"position must be a finite 3-vector, got {position!r}")
        target = self.T_world_base.actInv(pin.SE3(np.asarray(rotation, float), p))
        rng = np.random.default_rng(seed)
        ref = np.asarray(HOME_QPOS if q0 is None else q0, float)
        near = [ref] + [ref + rng.normal(0.0, 0.4, 6) for _ in range(restarts // 2)]
        far = [rng.uniform(np.maximum(self.lower, -np.pi), np.minimum(self.upper, np.pi))
               for _ in range(restarts - restarts // 2)]
        solutions: list[IKResult] = []
        best: IKResult | None = None
        for group in (near, far):  # random starts only if no start near q0 converges
            for start in group:
                res = self._solve(target, start, tol, max_iter)
                if res.position_error_m < tol and res.rotation_error_rad < 10 * tol:
                    solutions.append(res._replace(q=self._nearest_turn(res.q, ref)))
                elif best is None or res.position_error_m < best.position_error_m:
                    best = res
            if solutions:
                return min(solutions, key=lambda r: float(np.linalg.norm(r.q - ref)))
        starts = near + far
        raise IKError(
            f"no joint configuration puts tool0 at {p.round(4).tolist()} (tried {len(starts)} starts): best "
            f"residual {best.position_error_m * 1e3:.2f} mm, {np.degrees(best.rotation_error_rad):.2f} deg"
        )
