"""The right hand: its skeleton, the 21 keypoints, and the named hand poses.

Hand frame (the wrist mocap body): x along the fingers, y towards the thumb (palm down, right hand),
z out of the back of the hand. Finger flexion is a positive rotation about +y, which curls the fingers
towards the palm (-z).

Keypoints follow the usual hand-tracking order (MediaPipe, OpenPose, GANerated Hands)::

     0 wrist
     1 thumb CMC    2 thumb MCP    3 thumb IP     4 thumb tip
     5 index MCP    6 index PIP    7 index DIP    8 index tip
     9 middle MCP  10 middle PIP  11 middle DIP  12 middle tip
    13 ring MCP    14 ring PIP    15 ring DIP    16 ring tip
    17 little MCP  18 little PIP  19 little DIP  20 little tip

The estimator's hand point is the palm centre: the mean of the wrist and the four finger MCPs
(keypoints 0, 5, 9, 13, 17), which move rigidly with the wrist, whatever the fingers do.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from hair.errors import InvalidInputError, UnknownNameError

__all__ = [
    "BONES",
    "FINGERS",
    "HAND_JOINTS",
    "HAND_POSES",
    "KEYPOINTS",
    "PALM_CENTRE",
    "PALM_KEYPOINTS",
    "WRIST",
    "Finger",
    "HandPose",
    "hand_pose",
    "palm_point",
]

KEYPOINTS = (
    "wrist",
    "thumb_cmc", "thumb_mcp", "thumb_ip", "thumb_tip",
    "index_mcp", "index_pip", "index_dip", "index_tip",
    "middle_mcp", "middle_pip", "middle_dip", "middle_tip",
    "ring_mcp", "ring_pip", "ring_dip", "ring_tip",
    "little_mcp", "little_pip", "little_dip", "little_tip",
)  # fmt: skip
PALM_KEYPOINTS = (0, 5, 9, 13, 17)
_PALM_INDEX = np.array(PALM_KEYPOINTS)
BONES = tuple((0, 1 + 4 * f) for f in range(5)) + tuple(
    (1 + 4 * f + k, 2 + 4 * f + k) for f in range(5) for k in range(3)
)
"""Pairs of keypoint indices joined by a bone (for drawing the skeleton)."""


class Finger(NamedTuple):
    """One finger (or the thumb) of the skeleton, in the hand frame.

    base: position of its first keypoint (CMC for the thumb, MCP otherwise) [m].
    yaw: direction of the straight finger in the palm plane, from +x towards +y [rad].
    pitch: downward tilt of the straight finger [rad].
    lengths: the three segment lengths, base to tip [m].
    """

    name: str
    base: tuple[float, float, float]
    yaw: float
    pitch: float
    lengths: tuple[float, float, float]


FINGERS = (
    Finger("thumb", (-0.025, 0.025, -0.012), 0.9, 0.35, (0.045, 0.035, 0.030)),
    Finger("index", (0.045, 0.028, 0.0), 0.05, 0.0, (0.045, 0.027, 0.022)),
    Finger("middle", (0.048, 0.008, 0.0), 0.0, 0.0, (0.049, 0.030, 0.023)),
    Finger("ring", (0.045, -0.012, 0.0), -0.05, 0.0, (0.045, 0.028, 0.022)),
    Finger("little", (0.040, -0.030, 0.0), -0.12, 0.0, (0.036, 0.021, 0.020)),
)
WRIST = (-0.05, 0.0, 0.0)
PALM_CENTRE = tuple(float(np.mean([WRIST[i]] + [f.base[i] for f in FINGERS[1:]])) for i in range(3))
"""Mean of the wrist and the four finger MCPs in the skeleton's coordinates above. The rig shifts the
skeleton by -PALM_CENTRE, so the hand frame's origin (the mocap body) is exactly the palm point the
estimator receives, however the hand turns."""

HAND_JOINTS = tuple(f"{f.name}_{j}" for f in FINGERS for j in ("j1", "j2", "j3"))
"""Hinge joints, three per finger, base to tip (thumb: CMC, MCP, IP; fingers: MCP, PIP, DIP)."""


@dataclass(frozen=True)
class HandPose:
    """Flexion of every hand joint [rad] (HAND_JOINTS order) and the wrist's pitch [rad]: 0 with the
    palm down, -pi/2 with the fingers up and the palm facing forward (the stop gesture)."""

    flexion: tuple[float, ...]
    wrist_pitch: float = 0.0

    def __post_init__(self) -> None:
        if len(self.flexion) != len(HAND_JOINTS):
            raise InvalidInputError(f"HandPose.flexion needs {len(HAND_JOINTS)} angles, got {len(self.flexion)}")
        if not np.all(np.isfinite(self.flexion)) or not np.isfinite(self.wrist_pitch):
            raise InvalidInputError(f"HandPose angles must be finite, got {self.flexion}, {self.wrist_pitch}")

    def blend(self, other: HandPose, s: float) -> HandPose:
        """Linear interpolation in joint space, s in [0, 1]."""
        blended = object.__new__(HandPose)  # both ends are valid poses, so the blend is too
        object.__setattr__(blended, "flexion", tuple(a + (b - a) * s for a, b in zip(self.flexion, other.flexion)))
        object.__setattr__(blended, "wrist_pitch", self.wrist_pitch + (other.wrist_pitch - self.wrist_pitch) * s)
        return blended


POINT_WRIST_PITCH = 0.35
"""The pointing hand's wrist bent down by this [rad] on top of the hand's pitch: the straight index then
points 40 degrees below horizontal, some 20 degrees off the eye-fingertip line to a target on the table,
as real pointing's finger axis is (docs/robot.md)."""


def _pose(thumb, fingers, wrist_pitch=0.0, index=None) -> HandPose:
    index = fingers if index is None else index
    return HandPose((*thumb, *index, *fingers, *fingers, *fingers), wrist_pitch)


HAND_POSES: dict[str, HandPose] = {
    "open": _pose((0.0, 0.0, 0.0), (0.05, 0.05, 0.05)),
    "pre_grasp": _pose((0.35, 0.2, 0.15), (0.35, 0.45, 0.25)),
    "grasp": _pose((0.8, 0.6, 0.5), (1.0, 1.3, 0.8)),
    "point": _pose((0.8, 0.6, 0.5), (1.4, 1.6, 1.0), index=(0.0, 0.0, 0.0), wrist_pitch=POINT_WRIST_PITCH),
    "stop": _pose((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), wrist_pitch=-np.pi / 2),
}
"""Named hand poses: open, pre-grasp, grasp, point, stop."""


def hand_pose(name: str) -> HandPose:
    """A named pose, or an error listing the names."""
    if name not in HAND_POSES:
        raise UnknownNameError(f"unknown hand pose {name!r}; poses: {sorted(HAND_POSES)}")
    return HAND_POSES[name]


def palm_point(keypoints: np.ndarray) -> np.ndarray:
    """The estimator's hand point from keypoints of shape (21, 3): mean of PALM_KEYPOINTS."""
    return np.add.reduce(keypoints[_PALM_INDEX], axis=0) / len(PALM_KEYPOINTS)  # the mean, without np.mean's overhead
