"""What the run recorder draws the workcell with: Rerun shapes for MuJoCo geoms, colours, and the worker's
arms as polylines (the rig has none)."""

from __future__ import annotations

import mujoco
import numpy as np
import rerun as rr

from hair.sim.motion import MIRROR, SHOULDER

__all__ = ["arm_strips", "geom_archetype", "rgb"]

_G = mujoco.mjtGeom


def rgb(rgba) -> list[int]:
    """A MuJoCo RGBA (0-1) as Rerun's 0-255 integers."""
    return [round(255 * float(c)) for c in rgba[:4]]


def geom_archetype(m: mujoco.MjModel, g: int):
    """A Rerun shape for MuJoCo geom g in its own frame, or None for types without one."""
    t, size, color = int(m.geom_type[g]), m.geom_size[g], [rgb(m.geom_rgba[g])]
    if t == _G.mjGEOM_BOX:
        return rr.Boxes3D(half_sizes=[size], colors=color, fill_mode="solid")
    if t in (_G.mjGEOM_SPHERE, _G.mjGEOM_ELLIPSOID):
        half = [size[0]] * 3 if t == _G.mjGEOM_SPHERE else size
        return rr.Ellipsoids3D(half_sizes=[half], colors=color, fill_mode="solid")
    if t == _G.mjGEOM_CYLINDER:
        return rr.Cylinders3D(lengths=[2 * size[1]], radii=[size[0]], colors=color, fill_mode="solid")
    if t == _G.mjGEOM_CAPSULE:  # Rerun's capsule runs from its origin along +z
        return rr.Capsules3D(lengths=[2 * size[1]], radii=[size[0]], translations=[[0, 0, -size[1]]], colors=color)
    return None


_ARM_M = 0.72  # shoulder-to-wrist length of a straight arm


def arm_strips(body_pos: np.ndarray, body_xyzw: np.ndarray, keypoints: list, left: bool = False) -> np.ndarray:
    """Shoulder, elbow, wrist polylines of the worker's right arm (or ``left``) for the recording (the rig
    itself has no arm): the elbow drops below the shoulder-wrist line so the two halves keep the arm's
    length (or the arm is straight when the hand is further). Shape (n, 3, 3); a lost hand folds the arm
    to the shoulder."""
    x, y, z, w = body_xyzw[:, 0], body_xyzw[:, 1], body_xyzw[:, 2], body_xyzw[:, 3]
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    c, s_ = np.cos(yaw), np.sin(yaw)
    sx, sy, sz = SHOULDER * MIRROR if left else SHOULDER
    shoulder = body_pos + np.stack([c * sx - s_ * sy, s_ * sx + c * sy, np.full_like(c, sz)], axis=1)
    wrist = np.array([shoulder[k] if kp is None else kp[0] for k, kp in enumerate(keypoints)])
    d = np.linalg.norm(wrist - shoulder, axis=1)
    drop = np.sqrt(np.maximum((_ARM_M / 2) ** 2 - (d / 2) ** 2, 0.0))
    elbow = 0.5 * (shoulder + wrist) - drop[:, None] * np.array([0.0, 0.0, 1.0])
    return np.stack([shoulder, elbow, wrist], axis=1)
