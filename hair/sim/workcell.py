"""The compiled workcell and its state: the one place that steps MuJoCo."""

from __future__ import annotations

import mujoco
import numpy as np

from hair.robot.ur5 import ARM_JOINTS, HOME_QPOS
from hair.sim.frames import quat_from_matrix
from hair.sim.hand import HAND_JOINTS, KEYPOINTS
from hair.sim.layout import Layout
from hair.sim.scene import ARM_PREFIX, HUMAN_PREFIX, SceneError, build_model
from hair.sim.script import HumanState

__all__ = ["Workcell"]

_OBJ = {"body": mujoco.mjtObj.mjOBJ_BODY, "site": mujoco.mjtObj.mjOBJ_SITE, "joint": mujoco.mjtObj.mjOBJ_JOINT,
        "actuator": mujoco.mjtObj.mjOBJ_ACTUATOR, "camera": mujoco.mjtObj.mjOBJ_CAMERA}
_COUNT = {"body": "nbody", "site": "nsite", "joint": "njnt", "actuator": "nu", "camera": "ncam"}


class Workcell:
    """MjModel + MjData of a workcell with the worker posed by the script and the arm at home.

    Args:
        layout: The goal objects.
        timestep: Physics step [s] (1 ms by default).
    """

    def __init__(self, layout: Layout, timestep: float = 0.001) -> None:
        self.layout = layout
        self.model = build_model(layout, timestep)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._mocap = {part: int(m.body_mocapid[self.id("body", HUMAN_PREFIX + part)]) for part in ("body", "head", "hand")}
        self._fingers = np.array([self.id("actuator", HUMAN_PREFIX + j) for j in HAND_JOINTS])
        self._keypoints = np.array([self.id("site", f"{HUMAN_PREFIX}kp_{k}") for k in KEYPOINTS])
        self._head = self.id("body", HUMAN_PREFIX + "head")
        self.arm_qpos = np.array([m.jnt_qposadr[self.id("joint", ARM_PREFIX + j)] for j in ARM_JOINTS])
        self.arm_actuators = np.array([self.id("actuator", ARM_PREFIX + j) for j in ARM_JOINTS])
        self.reset()

    def id(self, kind: str, name: str) -> int:
        """MuJoCo id of a named element; an unknown name is an error listing the names of that kind."""
        i = mujoco.mj_name2id(self.model, _OBJ[kind], name)
        if i < 0:
            names = [mujoco.mj_id2name(self.model, _OBJ[kind], k) for k in range(getattr(self.model, _COUNT[kind]))]
            raise SceneError(f"no {kind} named {name!r} in the workcell; {kind}s: {names}")
        return int(i)

    @property
    def time(self) -> float:
        return float(self.data.time)

    def reset(self) -> None:
        """Time 0, the arm at home (qpos and actuator targets), everything at rest."""
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[self.arm_qpos] = HOME_QPOS
        self.data.ctrl[self.arm_actuators] = HOME_QPOS
        mujoco.mj_forward(self.model, self.data)

    def pose_human(self, state: HumanState, forward: bool = False) -> None:
        """Put the worker's mocap bodies and finger targets where the script says. Positions follow at
        the next physics step, or at once with ``forward`` (a kinematics pass)."""
        d = self.data
        for part, pos, rot in (("body", state.body_pos, None), ("head", state.head_pos, state.head_rot),
                               ("hand", state.hand_pos, state.hand_rot)):
            k = self._mocap[part]
            d.mocap_pos[k] = pos
            if rot is None:
                half = 0.5 * state.body_yaw
                d.mocap_quat[k] = (np.cos(half), 0.0, 0.0, np.sin(half))
            else:
                d.mocap_quat[k] = quat_from_matrix(rot)
        d.ctrl[self._fingers] = state.pose.flexion
        if forward:
            mujoco.mj_kinematics(self.model, d)

    def step(self, n: int = 1) -> None:
        """Advance the physics by n steps."""
        if n > 0:
            mujoco.mj_step(self.model, self.data, nstep=n)

    def keypoints(self) -> np.ndarray:
        """The 21 hand keypoints in the world frame [m]. Shape (21, 3); a copy."""
        return self.data.site_xpos[self._keypoints].copy()

    def hmd_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """HMD position [m] and rotation (columns: forward, left, up) in the world frame; copies."""
        return self.data.xpos[self._head].copy(), self.data.xmat[self._head].reshape(3, 3).copy()

    def warnings(self) -> dict[str, int]:
        """MuJoCo warnings raised so far, by name."""
        return {mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(self.data.warning) if w.number}
