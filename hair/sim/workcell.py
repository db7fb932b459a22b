"""The compiled workcell and its state: the one place that steps MuJoCo."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from hair.human.hand import FINGERS, HAND_JOINTS, KEYPOINTS, PALM_CENTRE, WRIST
from hair.robot.ur5 import ARM_JOINTS, HOME_QPOS
from hair.sim.frames import quat_from_matrix
from hair.sim.ghost import GhostArm
from hair.sim.human import LEFT
from hair.sim.layout import Layout
from hair.sim.rig_arm import ArmPose, RigArms
from hair.sim.scene import ARM_PREFIX, HUMAN_PREFIX, SceneError, build_model
from hair.sim.script import HumanState, Script

__all__ = ["BODY_REGIONS", "Workcell"]

_OBJ = {"body": mujoco.mjtObj.mjOBJ_BODY, "site": mujoco.mjtObj.mjOBJ_SITE, "joint": mujoco.mjtObj.mjOBJ_JOINT,
        "actuator": mujoco.mjtObj.mjOBJ_ACTUATOR, "camera": mujoco.mjtObj.mjOBJ_CAMERA, "geom": mujoco.mjtObj.mjOBJ_GEOM}
_COUNT = {"body": "nbody", "site": "nsite", "joint": "njnt", "actuator": "nu", "camera": "ncam", "geom": "ngeom"}


BODY_REGIONS = (("torso", "chest"), ("shoulders", "chest"), ("neck", "head"), ("skull", "head"), ("visor", "head"))
"""The rig's body geoms the judge checks for contacts, and the ISO/TS 15066 region each belongs to."""


class Workcell:
    """MjModel + MjData of a workcell with the worker posed by the script and the arm at home.

    Args:
        layout: The goal objects.
        timestep: Physics step [s] (1 ms by default).
        ghost: With the ghost arm and the goal hologram.
        left_hand: With the worker's left hand too (posed from ``HumanState.left_pos``).
    """

    def __init__(self, layout: Layout, timestep: float = 0.001, ghost: bool = True, left_hand: bool = False) -> None:
        self.layout = layout
        self.left_hand = left_hand
        self.model = build_model(layout, timestep, ghost, left_hand)
        self.data = mujoco.MjData(self.model)
        m = self.model
        parts = ("body", "head", "hand", "forearm", "upperarm") + (
            (LEFT + "hand", LEFT + "forearm", LEFT + "upperarm") if left_hand else ())
        self._mocap = {part: int(m.body_mocapid[self.id("body", HUMAN_PREFIX + part)]) for part in parts}
        sides = ("",) + ((LEFT,) if left_hand else ())  # the right hand's names, then the left's
        self._fingers = [np.array([self.id("actuator", HUMAN_PREFIX + p + j) for j in HAND_JOINTS]) for p in sides]
        self._keypoints = [np.array([self.id("site", f"{HUMAN_PREFIX}{p}kp_{k}") for k in KEYPOINTS]) for p in sides]
        self._head = self.id("body", HUMAN_PREFIX + "head")
        self.arm_qpos = np.array([m.jnt_qposadr[self.id("joint", ARM_PREFIX + j)] for j in ARM_JOINTS])
        self.arm_actuators = np.array([self.id("actuator", ARM_PREFIX + j) for j in ARM_JOINTS])
        self.arm_dofs = np.array([m.jnt_dofadr[self.id("joint", ARM_PREFIX + j)] for j in ARM_JOINTS])
        # Position servos apply kp (ctrl - q) - kv dq; commanding q_ref + (kv / kp) dq_ref turns that into
        # a PD on both position and velocity, so a moving reference is tracked without a velocity lag.
        bias = m.actuator_biasprm[self.arm_actuators]
        self._velocity_ff = bias[:, 2] / bias[:, 1]
        self._tool = self.id("site", ARM_PREFIX + "tool0")
        mount = self.id("site", "arm_mount")
        self.reset()
        self.mount_pos = self.data.site_xpos[mount].copy()
        self.mount_rot = self.data.site_xmat[mount].reshape(3, 3).copy()
        self.ghost = GhostArm(m, self.mount_pos, self.mount_rot) if ghost else None
        self._hologram = int(m.body_mocapid[self.id("body", "hologram")]) if ghost else -1
        self._hands = []  # per hand: its palm body and its geoms (palm and fingers)
        for p in sides:
            palm = self.id("body", f"{HUMAN_PREFIX}{p}hand")
            bodies = {palm} | {self.id("body", f"{HUMAN_PREFIX}{p}{f.name}_{k}") for f in FINGERS for k in (1, 2, 3)}
            self._hands.append((palm, np.array([g for g in range(m.ngeom) if m.geom_bodyid[g] in bodies])))
        arm_bodies = {m.body_rootid[self.id("body", ARM_PREFIX + "base_link")]}
        self._arm_geoms = np.array([g for g in range(m.ngeom) if m.geom_contype[g] and
                                    m.body_rootid[m.geom_bodyid[g]] in arm_bodies])
        self._fromto = np.zeros(6)
        # Per forearm, its body and its capsule: with the hands', the worker's contact geometry.
        self._forearms = [(self.id("body", f"{HUMAN_PREFIX}{p}forearm"),
                           np.array([self.id("body", f"{HUMAN_PREFIX}{p}forearm")])) for p in sides]
        self._forearms = [(b, np.array([g for g in range(m.ngeom) if m.geom_bodyid[g] == b])) for b, _ in self._forearms]
        self._forearm_bodies = {b for b, _ in self._forearms}
        # The rest of the worker the rig draws (passive geoms: no physics), for the judge's contacts.
        regions = BODY_REGIONS + tuple((p + "upperarm", "upper arm") for p in sides)
        self._body_geoms = np.array([self.id("geom", HUMAN_PREFIX + g) for g, _ in regions])
        self._body_regions = [region for _, region in regions]
        self.arms = RigArms()  # the worker's own arms (the loop draws them per run)
        self.arm_poses: dict[str, ArmPose] = {}  # each hand's arm as last posed
        if ghost:
            self.ghost.pose(self.data, HOME_QPOS)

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
        parts = [("body", state.body_pos, None), ("head", state.head_pos, state.head_rot),
                 ("hand", state.hand_pos, state.hand_rot)]
        if self.left_hand and state.left_pos is not None:
            parts.append((LEFT + "hand", state.left_pos, state.left_rot))
            d.ctrl[self._fingers[1]] = state.left_pose.flexion
        sides = [("", "right", state.hand_pos, state.hand_rot, 1.0)]
        if self.left_hand and state.left_pos is not None:
            sides.append((LEFT, "left", state.left_pos, state.left_rot, -1.0))
        for prefix, side, pos, rot, mirror in sides:
            centre = np.array(PALM_CENTRE) * (1.0, mirror, 1.0)
            wrist = pos + rot @ (np.array(WRIST) * (1.0, mirror, 1.0) - centre)
            arm = self.arm_poses[side] = self.arms.pose(state.body_pos, state.body_yaw, wrist, side)
            for part, start, end in (("forearm", wrist, arm.elbow), ("upperarm", arm.elbow, arm.shoulder)):
                k = self._mocap[prefix + part]
                d.mocap_pos[k] = start
                d.mocap_quat[k] = _x_towards(end - start)
        for part, pos, rot in parts:
            k = self._mocap[part]
            d.mocap_pos[k] = pos
            if rot is None:
                half = 0.5 * state.body_yaw
                d.mocap_quat[k] = (np.cos(half), 0.0, 0.0, np.sin(half))
            else:
                d.mocap_quat[k] = quat_from_matrix(rot)
        d.ctrl[self._fingers[0]] = state.pose.flexion
        if forward:
            mujoco.mj_kinematics(self.model, d)

    def step(self, n: int = 1) -> None:
        """Advance the physics by n steps."""
        if n > 0:
            mujoco.mj_step(self.model, self.data, nstep=n)

    def keypoints(self, left: bool = False) -> np.ndarray:
        """The 21 keypoints of the right hand (or the ``left``) in the world frame [m]. Shape (21, 3); a
        copy."""
        if left and not self.left_hand:
            raise SceneError("this workcell's worker has no left hand (Workcell(..., left_hand=True))")
        return self.data.site_xpos[self._keypoints[1 if left else 0]].copy()

    def hmd_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """HMD position [m] and rotation (columns: forward, left, up) in the world frame; copies."""
        return self.data.xpos[self._head].copy(), self.data.xmat[self._head].reshape(3, 3).copy()

    # -- the arm ----------------------------------------------------------------------------------
    def command_arm(self, q: np.ndarray, dq: np.ndarray) -> None:
        """Reference joint angles [rad] and velocities [rad/s] for the arm's position servos."""
        self.data.ctrl[self.arm_actuators] = q + self._velocity_ff * dq

    def follow(self, q: np.ndarray, dq: np.ndarray) -> None:
        """One physics step per row of reference angles ``q`` and velocities ``dq`` (each (n, 6)): the
        servos' targets set before each step, as :meth:`command_arm` then :meth:`step` would."""
        model, data, idx = self.model, self.data, self.arm_actuators
        targets = q + self._velocity_ff * dq
        for row in targets:
            data.ctrl[idx] = row
            mujoco.mj_step(model, data)

    def arm_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Measured joint angles and velocities of the real arm; copies."""
        return self.data.qpos[self.arm_qpos].copy(), self.data.qvel[self.arm_dofs].copy()

    def tool_position(self) -> np.ndarray:
        """The real arm's tool0 site [m]; a copy."""
        return self.data.site_xpos[self._tool].copy()

    def place_hologram(self, position: np.ndarray | None) -> None:
        """Show the goal hologram at ``position`` [m], or hide it (None)."""
        if self._hologram >= 0:
            self.data.mocap_pos[self._hologram] = (0.0, 0.0, -1.0) if position is None else position

    def hand_robot_distance(self, reach: float = 0.25) -> float:
        """Distance [m] from the worker's hands (palm and finger geoms) to the arm's links, exact when
        below ``reach`` and a lower bound (bounding spheres) above it."""
        return self._distance(self._hands, reach)

    def forearm_arm_distance(self, reach: float = 0.25) -> float:
        """Distance [m] from the worker's forearms to the arm's links (MuJoCo's narrow phase, negative when
        they overlap: with :meth:`hand_robot_distance`, the contact measure), exact below ``reach``, a
        lower bound above it."""
        return self._distance(self._forearms, reach)

    def body_contacts(self) -> list[tuple[str, float]]:
        """The worker's torso, shoulders, neck and head (the rig's own geometry, not the layer's model)
        where an arm link overlaps them: per overlap its body region (:data:`BODY_REGIONS`) and the speed
        of that link's centre [m/s]. Bounding spheres first, MuJoCo's narrow phase for the pairs that may
        touch."""
        m, d = self.model, self.data
        arm, body = self._arm_geoms, self._body_geoms
        gap = (np.linalg.norm(d.geom_xpos[arm][:, None, :] - d.geom_xpos[body][None, :, :], axis=2)
               - m.geom_rbound[arm][:, None] - m.geom_rbound[body][None, :])
        out, vel = [], np.zeros(6)
        for i, j in zip(*np.nonzero(gap < 0.0)):
            if mujoco.mj_geomDistance(m, d, int(body[j]), int(arm[i]), 0.05, self._fromto) < 0.0:
                mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_GEOM, int(arm[i]), vel, 0)
                out.append((self._body_regions[j], float(np.linalg.norm(vel[3:]))))
        return out

    def _distance(self, parts, reach: float) -> float:
        m, d = self.model, self.data
        out = math.inf
        arm = self._arm_geoms
        for body, geoms in parts:
            coarse = np.linalg.norm(d.geom_xpos[arm] - d.xpos[body], axis=1) - m.geom_rbound[arm] - 0.15
            if body in self._forearm_bodies:
                coarse -= m.geom_rbound[geoms].max()  # the forearm's body sits at the wrist, its capsule beyond
            near = arm[coarse < reach]
            if near.size == 0:
                out = min(out, float(max(coarse.min(), reach)))
                continue
            # MuJoCo's narrow phase pair by pair, nearest bounding spheres first, until a pair's bound
            # cannot lower the least distance found (the same minimum, fewer calls).
            bound = (np.linalg.norm(d.geom_xpos[geoms][:, None, :] - d.geom_xpos[near][None, :, :], axis=2)
                     - m.geom_rbound[geoms][:, None] - m.geom_rbound[near][None, :]).ravel()
            best = math.inf
            for k in np.argsort(bound, kind="stable"):
                if bound[k] >= best + 1e-9:
                    break
                h, a = divmod(int(k), near.size)
                best = min(best, mujoco.mj_geomDistance(m, d, int(geoms[h]), int(near[a]), reach, self._fromto))
            out = min(out, best)
        return float(out)

    def warnings(self) -> dict[str, int]:
        """MuJoCo warnings raised so far, by name."""
        return {mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(self.data.warning) if w.number}


def _x_towards(axis: np.ndarray) -> np.ndarray:
    """The unit quaternion (w, x, y, z) of the shortest turn of +x onto ``axis`` (the forearm capsule
    lies along its body's x)."""
    ax, ay, az = (float(v) for v in axis)
    n = math.sqrt(ax * ax + ay * ay + az * az) or 1.0
    ax, ay, az = ax / n, ay / n, az / n
    w = 1.0 + ax  # q = (1 + x.a, x cross a), normalised
    if w < 1e-9:
        return np.array([0.0, 0.0, 0.0, 1.0])  # pointing along -x: half a turn about z
    q = np.array([w, 0.0, -az, ay])
    return q / math.sqrt(w * w + az * az + ay * ay)


def posed_hand(layout: Layout, pose: str, over: str | None = None, hand: str = "right") -> tuple[np.ndarray, np.ndarray]:
    """The 21 keypoints and the HMD position of the worker's hand (``hand``: right or left) holding the
    named ``pose`` over the goal ``over`` (default: the layout's first), the fingers' servos settled:
    reference hands for the action classifier's tests and benchmark."""
    left = hand == "left"
    cell = Workcell(layout, ghost=False, left_hand=left)
    script = Script(layout)
    script.reach(over or layout.objects[0].name, duration=1.0, hand=hand).hand_pose(pose, 0.3, hand=hand).hold(0.3)
    state = script.build().state(1.6)
    cell.pose_human(state, forward=True)
    cell.step(400)
    cell.pose_human(state, forward=True)
    return cell.keypoints(left), state.head_pos.copy()
