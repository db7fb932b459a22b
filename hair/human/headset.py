"""Headset conventions, handled once: OpenXR's and Unity's frames and hand joints into the cell's.

HAIR's cell frame is right-handed with z up (the workcell, the traces, the estimator). A headset app
sends its poses in its engine's frame:

- ``openxr``: right-handed, +y up, -z forward (XR_REFERENCE_SPACE_TYPE_STAGE/LOCAL; a view looks along
  its -z);
- ``unity``: left-handed, +y up, +z forward (a camera looks along its +z);
- ``cell``: already the cell's frame (x forward, y left, z up; the HMD looks along its +x).

Points and rotations are turned into the cell's axes (x forward, y left, z up), then through the
calibration ``T_cell_from_headset`` (4x4; from referencing the arm in the HMD's cloud, docs/perception.md,
or one the user measured). Hand joints: OpenXR's XR_EXT_hand_tracking gives 26 per hand (palm, wrist,
thumb metacarpal to tip, and per finger metacarpal, proximal, intermediate, distal, tip), WebXR's
XRHand the same 25 without the palm; the action classifier reads the 21 of the usual hand-tracking order
(hair.human.hand), mapped in :data:`OPENXR_TO_21`. An answer's positions go back the other way
(:meth:`Headset.to_headset`), for an app that renders them in its own space.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from hair.errors import InvalidInputError

__all__ = ["ANSWER_FRAMES", "FRAMES", "OPENXR_TO_21", "WEBXR_TO_21", "Headset", "answer_to_headset", "forward_axis",
           "hand_joints", "level_frame"]

FRAMES = ("openxr", "unity", "cell")

_AXES = {
    # rows: the cell's x (forward), y (left), z (up) in the headset frame's coordinates
    "openxr": np.array([[0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]),  # a rotation
    "unity": np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]),  # a reflection (handedness)
    "cell": np.eye(3),
}
_FORWARD = {"openxr": np.array([0.0, 0.0, -1.0]), "unity": np.array([0.0, 0.0, 1.0]), "cell": np.array([1.0, 0.0, 0.0])}
"""The direction a head pose looks along, in its own (local) axes."""

OPENXR_TO_21 = (1, 2, 3, 4, 5, 7, 8, 9, 10, 12, 13, 14, 15, 17, 18, 19, 20, 22, 23, 24, 25)
"""For each of the 21 keypoints (wrist; thumb CMC, MCP, IP, tip; index MCP, PIP, DIP, tip; middle; ring;
little), the XR_EXT_hand_tracking joint it is: the wrist (1); the thumb's metacarpal, proximal, distal
and tip (2-5); of each finger the proximal (its MCP), intermediate (PIP), distal (DIP) and tip joints.
The palm (0) and the four finger metacarpals (6, 11, 16, 21) have no keypoint of their own."""


def level_frame(forward: np.ndarray) -> np.ndarray:
    """A head's rotation with no roll about a unit ``forward`` axis (the cell's frame, z up): columns
    forward, left (level), up; left is +y when looking straight up or down."""
    forward = np.asarray(forward, float)
    left = np.cross([0.0, 0.0, 1.0], forward)
    left = left / np.linalg.norm(left) if np.linalg.norm(left) > 1e-9 else np.array([0.0, 1.0, 0.0])
    return np.column_stack([forward, left, np.cross(forward, left)])


def forward_axis(frame: str) -> np.ndarray:
    """The local axis a head pose looks along in ``frame``."""
    return _FORWARD[_check_frame(frame)].copy()


def _check_frame(frame: str) -> str:
    if frame not in FRAMES:
        raise InvalidInputError(f"frame must be one of {list(FRAMES)}, got {frame!r}")
    return frame


WEBXR_TO_21 = tuple(j - 1 for j in OPENXR_TO_21)
"""The same for WebXR's 25 joints (XRHand: OpenXR's order without the palm)."""

_TO_21 = {26: list(OPENXR_TO_21), 25: list(WEBXR_TO_21)}


def hand_joints(joints: Sequence, where: str = "joints") -> np.ndarray:
    """The 21 keypoints from 26 OpenXR joints, 25 WebXR joints (or 21 already in order), shape (21, 3), in
    the frame given."""
    arr = np.asarray(joints, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] not in (21, 25, 26):
        raise InvalidInputError(f"{where} must be 26 OpenXR joints, 25 WebXR joints or 21 keypoints of 3 numbers, "
                                f"got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{where} must be finite numbers")
    return arr[_TO_21[arr.shape[0]]] if arr.shape[0] != 21 else arr


class Headset:
    """Poses of one headset app into the cell: ``frame`` (its engine's convention) and the calibration
    ``T_cell_from_headset`` (4x4, default identity: the headset's space, turned to z up, is the cell)."""

    def __init__(self, frame: str = "openxr", T_cell_from_headset: np.ndarray | None = None) -> None:
        self.frame = _check_frame(frame)
        T = np.eye(4) if T_cell_from_headset is None else np.asarray(T_cell_from_headset, dtype=float)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)) or not np.allclose(T[3], [0, 0, 0, 1]):
            raise InvalidInputError(f"T_cell_from_headset must be a finite 4x4 rigid transform, got {T.tolist()}")
        if not np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-6) or np.linalg.det(T[:3, :3]) < 0:
            raise InvalidInputError("T_cell_from_headset: its 3x3 part must be a rotation")
        self.T = T
        self._axes = _AXES[self.frame]
        self._M = T[:3, :3] @ self._axes  # the headset's axes into the cell's, once
        self._up_local = np.array((0.0, 1.0, 0.0) if self.frame != "cell" else (0.0, 0.0, 1.0))

    def point(self, p: Sequence[float]) -> np.ndarray:
        """A position [m] in the headset's frame, in the cell's."""
        return self.T[:3, :3] @ (self._axes @ np.asarray(p, dtype=float)) + self.T[:3, 3]

    def points(self, p: np.ndarray) -> np.ndarray:
        """Positions (n, 3) in the headset's frame, in the cell's."""
        return (np.asarray(p, dtype=float) @ self._axes.T) @ self.T[:3, :3].T + self.T[:3, 3]

    def direction(self, d: Sequence[float]) -> np.ndarray:
        """A direction in the headset's frame, in the cell's (unit length)."""
        v = self.T[:3, :3] @ (self._axes @ np.asarray(d, dtype=float))
        n = float(np.linalg.norm(v))
        if n < 1e-12:
            raise InvalidInputError(f"a direction must not be zero, got {list(d)}")
        return v / n

    def to_headset(self, p: Sequence[float]) -> np.ndarray:
        """A position [m] in the cell's frame, in the headset's (the inverse of :meth:`point`)."""
        return self._axes.T @ (self.T[:3, :3].T @ (np.asarray(p, dtype=float) - self.T[:3, 3]))

    def direction_to_headset(self, d: Sequence[float]) -> np.ndarray:
        """A direction in the cell's frame, in the headset's (the inverse of :meth:`direction`)."""
        return self._axes.T @ (self.T[:3, :3].T @ np.asarray(d, dtype=float))

    def rotation(self, quat_xyzw: Sequence[float]) -> np.ndarray:
        """A head orientation (quaternion x, y, z, w, in the headset's frame) as the cell's rotation
        matrix whose columns are the HMD's forward, left and up axes (as the workcell's HMD)."""
        try:
            x, y, z, w = (float(v) for v in quat_xyzw)
        except (TypeError, ValueError):
            x = y = z = w = math.nan
        n = math.sqrt(x * x + y * y + z * z + w * w)
        if not math.isfinite(n) or n < 1e-9:
            raise InvalidInputError(f"orientation must be a quaternion x, y, z, w, got {quat_xyzw!r}")
        # Its matrix in the headset's own axes: the unit quaternion's, written out in plain floats (scipy's
        # from_quat, or numpy's scalars, cost more than the rest of a frame's pose does).
        x, y, z, w = x / n, y / n, z / n, w / n
        local = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                          [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                          [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        # The local axes forward, left, up of the head, in the headset's frame, then in the cell's (one
        # matrix product; the cross product by hand, numpy's costs some 20-40 us for one pair).
        M = self._M @ local
        forward, up = (M @ _FORWARD[self.frame]).tolist(), (M @ self._up_local).tolist()
        nf, nu = math.sqrt(sum(v * v for v in forward)), math.sqrt(sum(v * v for v in up))
        forward, up = [v / nf for v in forward], [v / nu for v in up]
        left = [up[1] * forward[2] - up[2] * forward[1], up[2] * forward[0] - up[0] * forward[2],
                up[0] * forward[1] - up[1] * forward[0]]
        nl = math.sqrt(sum(v * v for v in left))
        left = [v / nl for v in left]
        return np.array([[forward[i], left[i], up[i]] for i in range(3)])


ANSWER_FRAMES = ("cell", "headset")
"""Where an answer's positions are given: the cell's frame (the default), or the headset's own."""


def answer_to_headset(answer: dict, headset: Headset) -> dict:
    """An output frame (hair/schemas/output_frame.schema.json) with its positions and directions in the
    ``headset``'s frame instead of the cell's, for an app that renders them in its own space: each hand's
    pointing ray, the goal points (a session's first answer), the hologram, the ghost's tool path and
    (``--cell``) the simulated arm's tool. Joint
    angles, distances and probabilities are frame-free and stay. A new answer: the one given is not
    changed (a robot bridge is told the cell's)."""

    def point(p: list | None) -> list | None:
        return None if p is None else np.round(headset.to_headset(p), 5).tolist()

    out = {**answer, "actions": dict(answer["actions"]), "frame": headset.frame}  # the given answer left as it is
    for hand, action in answer["actions"].items():
        if action.get("ray") is not None:
            origin, direction = action["ray"]
            out["actions"][hand] = {**action, "ray": [point(origin), np.round(headset.direction_to_headset(direction), 5).tolist()]}
    if "goals" in answer:
        out["goals"] = {g: point(p) for g, p in answer["goals"].items()}
    robot = answer.get("robot")
    if robot is not None:
        out["robot"] = {**robot, "hologram": point(robot["hologram"]),
                        "ghost": {**robot["ghost"], "tool": [point(p) for p in robot["ghost"]["tool"]]}}
        if "arm" in robot:
            out["robot"]["arm"] = {**robot["arm"], "tool": point(robot["arm"]["tool"])}
    return out
