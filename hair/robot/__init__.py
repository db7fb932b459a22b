"""The arm: its model (Pinocchio, same URDF as the MuJoCo arm)."""

from hair.robot.ur5 import (
    ARM_JOINTS,
    HOME_QPOS,
    TOOL_FRAME,
    pinocchio_model,
    robots_share_dir,
    ur5_urdf_path,
)

__all__ = ["ARM_JOINTS", "HOME_QPOS", "TOOL_FRAME", "pinocchio_model", "robots_share_dir", "ur5_urdf_path"]
