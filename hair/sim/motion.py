"""The worker's motion as a script compiles it: the state at any time (:class:`HumanState`), each hand's
timeline of poses and tracking losses, the ground truth of its reaches. :class:`hair.sim.script.Script`
writes it; the workcell poses the rig from it."""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from hair.human.hand import HAND_POSES, HandPose
from hair.sim.frames import yaw_pitch_matrix
from hair.sim.trajectory import Track, min_jerk

__all__ = ["HANDS", "HAND_PITCH", "HEAD_OFFSET", "MIRROR", "REST_HAND", "SHOULDER", "HandMotion", "HumanState",
           "Motion", "Reach", "yaw_matrix"]

HEAD_OFFSET = np.array([0.05, 0.0, 1.55])
"""HMD position in the body frame [m] (body frame: on the floor, x forward, z up)."""
SHOULDER = np.array([0.0, -0.18, 1.36])
"""Right shoulder in the body frame [m]; the hand's yaw follows the shoulder-to-hand direction."""
REST_HAND = np.array([0.22, -0.22, 0.95])
"""Palm centre at rest, in the body frame [m]."""
MIRROR = np.array([1.0, -1.0, 1.0])
"""The body frame's left-right mirror: the left hand's points are the right hand's times this."""
HANDS = ("right", "left")
"""The worker's hands; the right one acts unless an action names the left (``hand="left"``)."""
HAND_PITCH = 0.35
"""Downward tilt of the fingers while reaching [rad]."""


class Reach(NamedTuple):
    """One scripted reach: the true goal (None for a point), the hand motion's interval [s] and the hand."""

    goal: str | None
    t_start: float
    t_end: float
    hand: str = "right"


class HumanState(NamedTuple):
    """The worker at one instant, in the world frame."""

    t: float
    body_pos: np.ndarray
    body_yaw: float
    head_pos: np.ndarray
    head_rot: np.ndarray  # columns: forward (the HMD axis), left, up
    hand_pos: np.ndarray  # palm centre
    hand_rot: np.ndarray
    pose: HandPose
    tracked: bool
    truth: str | None
    left_pos: np.ndarray | None = None  # the left hand, when the script uses it
    left_rot: np.ndarray | None = None
    left_pose: HandPose | None = None
    left_tracked: bool = False

    def hands(self) -> dict[str, tuple[np.ndarray, bool]]:
        """Each hand the script uses, by hand: its palm centre and whether the script lets it be seen."""
        left = {} if self.left_pos is None else {"left": (self.left_pos, self.left_tracked)}
        return {"right": (self.hand_pos, self.tracked), **left}


def yaw_matrix(yaw: float) -> np.ndarray:
    """Rz(yaw): the body frame's rotation."""
    return yaw_pitch_matrix(yaw, 0.0)


@dataclass(frozen=True)
class HandMotion:
    """One hand's compiled timeline: its palm track (body frame), its pose changes (start, end, from,
    to) with the target pose names, and its tracking losses."""

    track: Track
    poses: tuple[tuple[float, float, HandPose, HandPose], ...]
    pose_names: tuple[str, ...]
    lost: tuple[tuple[float, float], ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "_starts", [p[0] for p in self.poses])

    def pose_at(self, t: float) -> HandPose:
        k = bisect.bisect_right(self._starts, t) - 1
        if k < 0:
            return HAND_POSES["open"]
        t0, t1, a, b = self.poses[k]
        return b if t >= t1 else a.blend(b, min_jerk((t - t0) / (t1 - t0)))

    def pose_name_at(self, t: float) -> str | None:
        """The named pose held at ``t`` (the ground truth of the hand action), None while the hand
        changes between two poses."""
        k = bisect.bisect_right(self._starts, t) - 1
        if k < 0:
            return "open"
        return self.pose_names[k] if t >= self.poses[k][1] else None

    def tracked_at(self, t: float) -> bool:
        return not any(t0 <= t < t1 for t0, t1 in self.lost)


@dataclass(frozen=True)
class Motion:
    """A compiled script: the worker's state as a function of time (the right hand's timeline in
    ``hand``, ``poses``, ``lost`` and ``pose_names``, also as a :class:`HandMotion` ``right``; the left's,
    if the script used it, in ``left``)."""

    duration: float
    body_pos: np.ndarray
    yaw: Track
    hand: Track  # palm centre, body frame
    gaze: Track  # HMD forward, body frame
    poses: tuple[tuple[float, float, HandPose, HandPose], ...]
    lost: tuple[tuple[float, float], ...]
    truth_changes: tuple[tuple[float, str | None], ...]
    reaches: tuple[Reach, ...]
    pose_names: tuple[str, ...] = ()  # the target pose of each entry of ``poses``
    left: HandMotion | None = None
    lean: Track | None = None  # the torso and head's offset from where the worker stands, body frame

    def __post_init__(self) -> None:
        object.__setattr__(self, "right", HandMotion(self.hand, self.poses, self.pose_names, self.lost))
        object.__setattr__(self, "_truth_starts", [c[0] for c in self.truth_changes])

    def pose_at(self, t: float) -> HandPose:
        return self.right.pose_at(t)

    def timeline(self, side: str) -> HandMotion | None:
        """The hand ``side``'s timeline (``right`` or ``left``; None for a left hand the script never used)."""
        return self.right if side == "right" else self.left

    def pose_name_at(self, t: float, hand: str = "right") -> str | None:
        """The named pose the hand holds at ``t`` (the ground truth of the hand action), None while the
        hand changes between two poses (and for a left hand the script never used)."""
        timeline = self.timeline(hand)
        return None if timeline is None else timeline.pose_name_at(t)

    def truth_at(self, t: float) -> str | None:
        k = bisect.bisect_right(self._truth_starts, t) - 1
        return self.truth_changes[k][1] if k >= 0 else None

    def tracked_at(self, t: float) -> bool:
        return self.right.tracked_at(t)

    def state(self, t: float) -> HumanState:
        yaw = float(self.yaw(t)[0])
        rz = yaw_matrix(yaw)
        hand_b = self.hand(t)
        pose = self.pose_at(t)
        rel = hand_b - SHOULDER
        hand_rot = rz @ yaw_pitch_matrix(math.atan2(rel[1], rel[0]), HAND_PITCH + pose.wrist_pitch)
        fx, fy, fz = (rz @ self.gaze(t)).tolist()
        h = math.hypot(fx, fy) or 1e-12  # left = z x forward, horizontal; up = forward x left
        lx, ly = -fy / h, fx / h
        head_rot = np.array([[fx, lx, -fz * ly], [fy, ly, fz * lx], [fz, 0.0, fx * ly - fy * lx]])
        body = self.body_pos if self.lean is None else self.body_pos + rz @ self.lean(t)  # the torso, head with it
        state = HumanState(
            t, body, yaw, body + rz @ HEAD_OFFSET, head_rot, self.body_pos + rz @ hand_b,
            hand_rot, pose, self.tracked_at(t), self.truth_at(t),
        )
        if self.left is None:
            return state
        left_b = self.left.track(t)
        left_pose = self.left.pose_at(t)
        rel = left_b - SHOULDER * MIRROR
        left_rot = rz @ yaw_pitch_matrix(math.atan2(rel[1], rel[0]), HAND_PITCH + left_pose.wrist_pitch)
        return state._replace(left_pos=self.body_pos + rz @ left_b, left_rot=left_rot, left_pose=left_pose,
                              left_tracked=self.left.tracked_at(t))

    def truth_segments(self) -> list[tuple[float, float, str | None]]:
        """Ground truth as [t_start, t_end, goal or None] rows covering [0, duration]."""
        rows = []
        for k, (t0, goal) in enumerate(self.truth_changes):
            t1 = self.truth_changes[k + 1][0] if k + 1 < len(self.truth_changes) else self.duration
            if t1 > t0:
                rows.append((t0, t1, goal))
        return rows
