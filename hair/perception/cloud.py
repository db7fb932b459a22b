"""Depth images to point clouds (pinhole model, OpenCV camera axes: x right, y down, z forward)."""

from __future__ import annotations

import numpy as np

from hair.errors import InvalidInputError
from hair.types import Intrinsics

__all__ = ["Intrinsics", "backproject", "check_points", "check_pose", "valid_depth"]


def check_points(points, name: str) -> np.ndarray:
    """``points`` as a finite float array of shape (n, 3), or a clear error naming ``name``."""
    arr = np.asarray(points, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise InvalidInputError(f"{name} must have shape (n, 3), got {arr.shape}")
    bad = ~np.isfinite(arr).all(axis=1)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise InvalidInputError(f"{name} must be finite, got {arr[k].tolist()} at row {k}")
    return arr


def check_pose(T, name: str) -> np.ndarray:
    """``T`` as a rigid 4x4 transform (orthonormal rotation, last row 0 0 0 1), or a clear error."""
    arr = np.asarray(T, dtype=float)
    if arr.shape != (4, 4) or not np.isfinite(arr).all():
        raise InvalidInputError(f"{name} must be a finite 4x4 matrix, got shape {arr.shape}")
    R = arr[:3, :3]
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0 or \
            not np.allclose(arr[3], [0, 0, 0, 1]):
        raise InvalidInputError(f"{name} must be a rigid transform (rotation and translation), got {arr.tolist()}")
    return arr


def valid_depth(depth: np.ndarray, max_depth: float) -> np.ndarray:
    """Where a depth image holds a return: finite, > 0 and within ``max_depth`` [m]. Same shape."""
    return np.isfinite(depth) & (depth > 0.0) & (depth <= max_depth)


def backproject(depth, intrinsics: Intrinsics, T_world_camera=None, max_depth: float = 4.0
                ) -> tuple[np.ndarray, np.ndarray]:
    """Points of a depth image [m, along the optical axis]; pixels without depth (0, NaN, beyond
    ``max_depth``) are dropped.

    Returns:
        The points in the world frame (in the camera frame without ``T_world_camera``), shape (n, 3),
        and the flat pixel index of each, shape (n,), to look up colours or masks.
    """
    d = np.asarray(depth, dtype=float)
    k = intrinsics
    if d.shape != (k.height, k.width):
        raise InvalidInputError(f"depth must have shape ({k.height}, {k.width}) as its intrinsics, got {d.shape}")
    if not max_depth > 0:
        raise InvalidInputError(f"max_depth must be > 0, got {max_depth!r}")
    flat = d.ravel()
    index = np.flatnonzero(valid_depth(flat, max_depth))
    z = flat[index]
    v, u = np.divmod(index, k.width)
    pts = np.column_stack([(u + 0.5 - k.cx) / k.fx * z, (v + 0.5 - k.cy) / k.fy * z, z])
    if T_world_camera is not None:
        T = check_pose(T_world_camera, "T_world_camera")
        pts = pts @ T[:3, :3].T + T[:3, 3]
    return pts, index
