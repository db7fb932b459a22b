"""The arm as capsules: one per link, fitted once to the link's URDF meshes, posed by Pinocchio.

The safety layer needs the least distance from the worker to the arm at the HMD rate, so the arm is
a handful of capsules rather than its meshes: each link's mesh surface (:mod:`hair.robot.surface`'s
samples, in the link's joint frame) gets the segment along its principal axis that spans it and the
radius that encloses every sample, plus a small pad for the points between samples. The capsules are
therefore never inside the arm's surface; distances to them are lower bounds of the true distance.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import pinocchio as pin

from hair.errors import InvalidInputError

__all__ = ["PAD_M", "ArmCapsules"]

PAD_M = 0.005
"""Added to each fitted radius [m]: covers the surface between the 5 mm samples."""


@lru_cache(maxsize=1)
def _fit() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per link capsule: its joint index, its segment's ends in that joint's frame (K, 3) twice and its
    radius (K,)."""
    from hair.robot.surface import _geometry, _link_samples

    _model, geom = _geometry()
    by_joint: dict[int, list[np.ndarray]] = {}
    for k, pts in _link_samples(0.005):
        obj = geom.geometryObjects[k]
        M = obj.placement
        by_joint.setdefault(int(obj.parentJoint), []).append(pts @ M.rotation.T + M.translation)
    joints, starts, ends, radii = [], [], [], []
    for joint, parts in sorted(by_joint.items()):
        pts = np.concatenate(parts)
        centre = pts.mean(axis=0)
        axis = np.linalg.svd(pts - centre, full_matrices=False)[2][0]
        s = (pts - centre) @ axis
        off = pts - centre - np.outer(s, axis)
        r_perp = np.linalg.norm(off, axis=1)
        # Shorten the segment by the radius at each end where the link's end is round: a point's distance
        # to the segment is what matters, so the ends are pulled in while every sample stays covered.
        lo, hi = float(s.min()), float(s.max())
        radius = float(r_perp.max())
        lo_c, hi_c = min(lo + radius, (lo + hi) / 2), max(hi - radius, (lo + hi) / 2)
        a, b = centre + lo_c * axis, centre + hi_c * axis
        seg = b - a
        u = np.clip(((pts - a) @ seg) / max(float(seg @ seg), 1e-12), 0.0, 1.0)
        radius = float(np.linalg.norm(pts - (a + u[:, None] * seg), axis=1).max())
        joints.append(joint)
        starts.append(a)
        ends.append(b)
        radii.append(radius + PAD_M)
    return np.array(joints), np.array(starts), np.array(ends), np.array(radii)


class ArmCapsules:
    """The arm's link capsules in the world frame at given joint angles.

    Args:
        T_world_base: The arm base's pose in the world frame, a 4x4 matrix.
    """

    def __init__(self, T_world_base: np.ndarray | None = None) -> None:
        from hair.robot.surface import _geometry

        self.model = _geometry()[0]
        self.data = self.model.createData()
        T = np.eye(4) if T_world_base is None else np.asarray(T_world_base, float)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise InvalidInputError(f"T_world_base must be a finite 4x4 matrix, got shape {T.shape}")
        self._T = T
        self.joints, a, b, self.radii = _fit()
        if len(set(self.joints.tolist())) != len(self.joints):
            raise AssertionError("one capsule per joint frame expected")  # _fit groups by joint
        # Per capsule, its two ends as homogeneous columns in its joint's frame: (K, 4, 2).
        self._local = np.stack([np.c_[a, np.ones(len(a))], np.c_[b, np.ones(len(b))]], axis=2)
        self._joint_list = self.joints.tolist()

    @property
    def count(self) -> int:
        return len(self.radii)

    def ends(self, q) -> tuple[np.ndarray, np.ndarray]:
        """The capsules' segment ends in the world frame [m] for joint angles ``q``: two (K, 3) arrays."""
        q = np.asarray(q, float)
        if q.shape != (self.model.nq,) or not math.isfinite(float(q.sum())):
            raise InvalidInputError(f"q must be {self.model.nq} finite joint angles, got {q.tolist() if q.ndim <= 1 else q.shape}")
        pin.forwardKinematics(self.model, self.data, q)
        oMi = self.data.oMi
        M = np.array([oMi[j].np for j in self._joint_list])  # (K, 4, 4), homogeneous
        world = self._T @ (M @ self._local)  # (K, 4, 2)
        return world[:, :3, 0], world[:, :3, 1]
