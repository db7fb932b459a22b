"""Posing the ghost arm: forward kinematics of the arm's own model, copied onto the ghost's mocap bodies.

The ghost (built by hair.sim.scene) is one mocap body per arm link. A private MjData of
robots/ur5/ur5.xml computes the link poses for a joint configuration; the mount's pose carries them
into the workcell.
"""

from __future__ import annotations

import mujoco
import numpy as np

from hair.paths import data_dir
from hair.sim.scene import GHOST_PREFIX

__all__ = ["GhostArm"]


class GhostArm:
    """Sets the ghost's link poses in a workcell's MjData for joint angles q."""

    def __init__(self, model: mujoco.MjModel, mount_pos: np.ndarray, mount_rot: np.ndarray) -> None:
        self._arm = mujoco.MjModel.from_xml_path(str(data_dir("robots") / "ur5" / "ur5.xml"))
        self._data = mujoco.MjData(self._arm)
        self._links: list[tuple[int, int]] = []  # (arm body id, workcell mocap id)
        for b in range(1, self._arm.nbody):
            name = GHOST_PREFIX + mujoco.mj_id2name(self._arm, mujoco.mjtObj.mjOBJ_BODY, b)
            wid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
            if wid >= 0:
                self._links.append((b, int(model.body_mocapid[wid])))
        self._pos = np.asarray(mount_pos, float)
        self._rot = np.asarray(mount_rot, float)
        self._quat = np.empty(4)
        mujoco.mju_mat2Quat(self._quat, self._rot.ravel())

    def pose(self, data: mujoco.MjData, q: np.ndarray) -> None:
        """Put the ghost at joint angles ``q`` (shape (6,))."""
        self._data.qpos[:] = q
        mujoco.mj_kinematics(self._arm, self._data)
        for b, k in self._links:
            data.mocap_pos[k] = self._pos + self._rot @ self._data.xpos[b]
            mujoco.mju_mulQuat(data.mocap_quat[k], self._quat, self._data.xquat[b])

    def hide(self, data: mujoco.MjData) -> None:
        for _, k in self._links:
            data.mocap_pos[k] = (0.0, 0.0, -2.0)
