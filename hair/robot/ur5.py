"""Where the UR5's source lives, and its Pinocchio model.

The arm is the CB-series UR5 of ``example-robot-data`` (``ur_description/urdf/ur5_robot.urdf``). Its
wheel installs data under ``<site-packages>/cmeel.prefix/share/example-robot-data/robots`` and has no
Python module, so the folder is found on ``sys.path``.
"""

from __future__ import annotations

import sys
from functools import lru_cache
from pathlib import Path

from hair.errors import HairError

__all__ = ["ARM_JOINTS", "HOME_QPOS", "TOOL_FRAME", "pinocchio_model", "robots_share_dir", "ur5_urdf_path"]

ARM_JOINTS = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)
"""The arm's joints in chain order (the URDF's and Pinocchio's q order)."""

HOME_QPOS = (0.0, -1.5707963267948966, 1.5707963267948966, -1.5707963267948966, -1.5707963267948966, 0.0)
"""Home configuration [rad]: upper arm up, forearm forward, tool pointing down."""

TOOL_FRAME = "tool0"


class RobotModelError(HairError):
    """The arm's model files cannot be found or loaded."""


def robots_share_dir() -> Path:
    """``.../cmeel.prefix/share/example-robot-data/robots`` of the installed example-robot-data."""
    for entry in sys.path:
        candidate = Path(entry) / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if candidate.is_dir():
            return candidate
    raise RobotModelError(
        "example-robot-data is not installed: no cmeel.prefix/share/example-robot-data/robots on sys.path "
        "(pip install example-robot-data)"
    )


def ur5_urdf_path() -> Path:
    """The UR5 URDF that both MuJoCo's arm and Pinocchio's model are made from."""
    path = robots_share_dir() / "ur_description" / "urdf" / "ur5_robot.urdf"
    if not path.is_file():
        raise RobotModelError(f"the UR5 URDF is missing from example-robot-data: {path}")
    return path


@lru_cache(maxsize=1)
def pinocchio_model():
    """Pinocchio model of the UR5 URDF (kinematics and dynamics; no geometry)."""
    import pinocchio as pin

    return pin.buildModelFromUrdf(str(ur5_urdf_path()))
