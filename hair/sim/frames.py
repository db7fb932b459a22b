"""Small frame helpers for the rig, built on MuJoCo's own quaternion routines (wxyz, MuJoCo order)."""

from __future__ import annotations

import math

import mujoco
import numpy as np

__all__ = ["look_matrix", "quat_from_matrix", "yaw_pitch_matrix"]


def quat_from_matrix(rot: np.ndarray) -> np.ndarray:
    """wxyz quaternion of a rotation matrix. Shape (3, 3) -> (4,)."""
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rot, dtype=float).ravel())
    return quat


def yaw_pitch_matrix(yaw: float, pitch: float) -> np.ndarray:
    """Rz(yaw) @ Ry(pitch): x turned left by yaw, then tilted down by pitch [rad] (the product written
    out: this runs twice per HMD sample)."""
    cy, sy, cp, sp = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch)
    return np.array([[cy * cp, -sy, cy * sp], [sy * cp, cy, sy * sp], [-sp, 0.0, cp]])


def look_matrix(forward: np.ndarray) -> np.ndarray:
    """Rotation whose x axis is ``forward`` and whose y axis stays horizontal (no roll)."""
    x = np.asarray(forward, float) / np.linalg.norm(forward)
    y = np.cross([0.0, 0.0, 1.0], x)
    n = np.linalg.norm(y)
    y = np.array([0.0, 1.0, 0.0]) if n < 1e-9 else y / n
    z = np.cross(x, y)
    return np.column_stack([x, y, z])
