"""Perception on HMD data: depth images to point clouds, HMD <-> robot referencing, goal detection.

Depends on numpy and small_gicp only (never on the simulator), so it runs unchanged on recorded or live
HMD depth data. The paper's semi-automatic referencing: a rough user guess of the robot's pose, the HMD
point cloud filtered around it, and a registration (GICP, small_gicp) that fits the arm's model into it.
"""

from hair.perception.cloud import Intrinsics, backproject
from hair.perception.detection import Detection, GoalSpec, detect_goals, fuse
from hair.perception.referencing import (
    Referencing,
    ReferencingError,
    perturb_pose,
    reference,
)

__all__ = [
    "Detection",
    "GoalSpec",
    "Intrinsics",
    "Referencing",
    "ReferencingError",
    "backproject",
    "detect_goals",
    "fuse",
    "perturb_pose",
    "reference",
]
