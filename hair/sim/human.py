"""The worker's rig as its own MJCF part: a body, a head carrying the HMD camera, a right hand, and
optionally a left hand.

All are mocap bodies (posed by the script each HMD tick); the fingers hang off the hand on hinge
joints driven by position actuators towards the named hand poses. Nothing of the worker pushes
anything: the rig is what the HMD measures, not a physical obstacle. The hands and forearms have
collision geometry whose contacts with the arm MuJoCo detects but never resolves (the measure the
safety layer is judged by).

Names (before the ``human/`` prefix the workcell adds): bodies ``body``, ``head``, ``hand``, ``forearm``; cameras
``hmd`` (the display's view) and ``depth`` (the wider depth sensor), both looking along the head's +x
axis; sites ``kp_<keypoint>`` in the order of :data:`hair.human.hand.KEYPOINTS`; actuators named after
:data:`hair.human.hand.HAND_JOINTS`. The left hand is the right one mirrored (finger bases and yaws
reflected across the hand's x-z plane; flexion about the same axis curls it towards its palm), its
names prefixed ``left_`` (:data:`LEFT`).
"""

from __future__ import annotations

import mujoco
import numpy as np

from hair.human.hand import FINGERS, PALM_CENTRE, WRIST
from hair.robot.worker import FOREARM_M, FOREARM_RADIUS_M, UPPER_ARM_M, UPPER_ARM_RADIUS_M
from hair.sim.frames import quat_from_matrix, yaw_pitch_matrix

__all__ = ["DEPTH_FOVY_DEG", "HEAD_HEIGHT", "HMD_FOVY_DEG", "LEFT", "SKIN", "SUIT", "human_spec"]

LEFT = "left_"
"""Name prefix of the left hand's bodies, joints, sites and actuators."""

HMD_FOVY_DEG = 29.0
"""Vertical field of view of the HMD camera [deg] (HoloLens 2: 43 x 29 degrees)."""
DEPTH_FOVY_DEG = 60.0
"""Vertical field of view of the HMD's depth (spatial-mapping) camera [deg]: wider than the display."""
HEAD_HEIGHT = 1.55
SKIN = (0.87, 0.68, 0.55, 1.0)
SUIT = (0.25, 0.4, 0.55, 1.0)
FINGER_KP = 0.4  # [N m / rad] with critical damping: settles in ~0.1 s
_PASSIVE = dict(contype=0, conaffinity=0)
_CAPSULE = mujoco.mjtGeom.mjGEOM_CAPSULE


def _body(spec: mujoco.MjSpec) -> None:
    body = spec.worldbody.add_body(name="body", mocap=True)
    # Kept slim and a little behind the head, so the HMD looking down at the table does not see it.
    body.add_geom(name="torso", type=_CAPSULE, fromto=[-0.05, 0, 1.0, -0.05, 0, 1.32], size=[0.12, 0, 0], rgba=SUIT, **_PASSIVE)
    body.add_geom(name="hips", type=_CAPSULE, fromto=[-0.05, -0.1, 0.92, -0.05, 0.1, 0.92], size=[0.11, 0, 0], rgba=SUIT, **_PASSIVE)
    for side, y in (("left", 0.09), ("right", -0.09)):
        body.add_geom(name=f"leg_{side}", type=_CAPSULE, fromto=[0, y, 0.06, 0, y, 0.85], size=[0.07, 0, 0],
                      rgba=(0.2, 0.2, 0.25, 1), **_PASSIVE)
    body.add_geom(name="shoulders", type=_CAPSULE, fromto=[-0.05, -0.19, 1.36, -0.05, 0.19, 1.36], size=[0.05, 0, 0], rgba=SUIT, **_PASSIVE)
    body.add_geom(name="neck", type=_CAPSULE, fromto=[-0.05, 0, 1.36, -0.04, 0, 1.45], size=[0.045, 0, 0], rgba=SKIN, **_PASSIVE)


def _head(spec: mujoco.MjSpec) -> None:
    head = spec.worldbody.add_body(name="head", mocap=True, pos=[0.05, 0, HEAD_HEIGHT])
    head.add_geom(name="skull", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.095, 0, 0], pos=[-0.11, 0, 0.0], rgba=SKIN, **_PASSIVE)
    head.add_geom(name="visor", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.02, 0.09, 0.035], pos=[-0.035, 0, 0.0],
                  rgba=(0.1, 0.1, 0.12, 0.85), **_PASSIVE)
    head.add_site(name="hmd", size=[0.01, 0, 0], group=4)
    # MuJoCo cameras look along their -z axis: x = -head y (right), y = head z (up) puts -z on head +x.
    # The camera sits at the head frame's origin, 1.5 cm in front of the visor.
    head.add_camera(name="hmd", xyaxes=[0, -1, 0, 0, 0, 1], fovy=HMD_FOVY_DEG)
    head.add_camera(name="depth", xyaxes=[0, -1, 0, 0, 0, 1], fovy=DEPTH_FOVY_DEG)


def _hand(spec: mujoco.MjSpec, left: bool = False) -> None:
    p, mirror = (LEFT, -1.0) if left else ("", 1.0)
    hand = spec.worldbody.add_body(name=f"{p}hand", mocap=True, pos=[0.25, -0.2 * mirror, 0.95])
    centre = np.array(PALM_CENTRE) * [1.0, mirror, 1.0]
    hand.add_geom(name=f"{p}palm", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.048, 0.04, 0.012],
                  pos=(np.array([0.0, 0.0, 0.0]) - centre).tolist(), rgba=SKIN, **_PASSIVE)
    # The forearm, from the wrist towards the elbow along its +x, and the upper arm from the elbow towards
    # the shoulder (posed from the rig's own arm, hair.sim.rig_arm, not from the layer's body model).
    forearm = spec.worldbody.add_body(name=f"{p}forearm", mocap=True, pos=[0.0, 0.0, -1.0])
    forearm.add_geom(name=f"{p}forearm", type=_CAPSULE, fromto=[0, 0, 0, FOREARM_M, 0, 0], size=[FOREARM_RADIUS_M, 0, 0],
                     rgba=SKIN, **_PASSIVE)
    upper = spec.worldbody.add_body(name=f"{p}upperarm", mocap=True, pos=[0.0, 0.0, -1.0])
    upper.add_geom(name=f"{p}upperarm", type=_CAPSULE, fromto=[0, 0, 0, UPPER_ARM_M, 0, 0], size=[UPPER_ARM_RADIUS_M, 0, 0],
                   rgba=SUIT, **_PASSIVE)
    hand.add_site(name=f"{p}kp_wrist", pos=(np.array(WRIST) * [1.0, mirror, 1.0] - centre).tolist(), size=[0.006, 0, 0],
                  group=4)
    joints = []
    for finger in FINGERS:
        parent = hand
        pos = (np.array(finger.base) * [1.0, mirror, 1.0] - centre).tolist()
        quat = quat_from_matrix(yaw_pitch_matrix(mirror * finger.yaw, finger.pitch))
        names = ("cmc", "mcp", "ip", "tip") if finger.name == "thumb" else ("mcp", "pip", "dip", "tip")
        for k, length in enumerate(finger.lengths):
            seg = parent.add_body(name=f"{p}{finger.name}_{k + 1}", pos=pos, quat=quat, gravcomp=1.0)
            joints.append(seg.add_joint(name=f"{p}{finger.name}_j{k + 1}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 1, 0],
                                        range=[-0.3, 1.8], armature=1e-4, damping=[0.002, 0, 0]))
            seg.add_geom(name=f"{p}{finger.name}_{k + 1}", type=_CAPSULE, fromto=[0, 0, 0, length, 0, 0],
                         size=[0.009 - 0.0015 * k, 0, 0], rgba=SKIN, mass=0.01, **_PASSIVE)
            seg.add_site(name=f"{p}kp_{finger.name}_{names[k]}", size=[0.005, 0, 0], group=4)
            parent, pos, quat = seg, [length, 0, 0], [1, 0, 0, 0]
        parent.add_site(name=f"{p}kp_{finger.name}_{names[3]}", pos=pos, size=[0.005, 0, 0], group=4)
    for joint in joints:
        act = spec.add_actuator(name=joint.name, target=joint.name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=FINGER_KP, dampratio=1.0)


def human_spec(left_hand: bool = False) -> mujoco.MjSpec:
    """A fresh spec of the worker's rig, with the left hand too if ``left_hand``."""
    spec = mujoco.MjSpec()
    spec.modelname = "human"
    spec.compiler.degree = False  # joint ranges below are in radians
    _body(spec)
    _head(spec)
    _hand(spec)
    if left_hand:
        _hand(spec, left=True)
    return spec
