"""The workcell composes, loads and steps cleanly; its parts are where they should be."""

import mujoco
import numpy as np
import pytest

from hair.human.hand import KEYPOINTS
from hair.robot import HOME_QPOS
from hair.sim.layout import layout_names, load_layout
from hair.sim.scene import SceneError, build_model
from hair.sim.workcell import Workcell


@pytest.mark.parametrize("layout", layout_names())
def test_every_workcell_loads_and_steps_without_mujoco_warnings(layout):
    cell = Workcell(load_layout(layout))
    cell.step(2000)
    assert cell.warnings() == {}
    assert np.abs(cell.data.qpos[cell.arm_qpos] - HOME_QPOS).max() < 1e-3  # the arm holds home


def test_both_layouts_ship_and_the_paper_goals_run_left_to_right():
    assert {"paper_arc", "table_six"} <= set(layout_names())
    arc = load_layout("paper_arc")
    assert [o.name for o in arc.objects] == ["cylinder", "cube", "sphere"]
    assert [o.shape for o in arc.objects] == ["cylinder", "box", "sphere"]
    ys = [o.position[1] for o in arc.objects]
    assert ys == sorted(ys, reverse=True)  # +y is the worker's left: cylinder left, sphere right
    radii = [np.hypot(*o.position[:2]) for o in arc.objects]
    assert np.ptp(radii) < 1e-3  # a circular arc around the worker
    assert len(load_layout("table_six").objects) == 6


def test_goals_are_within_the_arms_reach(tmp_path):
    cell = Workcell(load_layout("paper_arc"))
    shoulder = cell.data.xpos[cell.id("body", "ur5/shoulder_link")]
    for obj in cell.layout.objects:
        assert np.linalg.norm(np.array(obj.grasp_point) + [0, 0, 0.1] - shoulder) < 0.85  # UR5 reach


def test_hmd_camera_looks_along_the_heads_forward_axis():
    cell = Workcell(load_layout("paper_arc"))
    cam = cell.id("camera", "human/hmd")
    _head, rot = cell.hmd_pose()
    view = -cell.data.cam_xmat[cam].reshape(3, 3)[:, 2]  # MuJoCo cameras look along -z
    np.testing.assert_allclose(view, rot[:, 0], atol=1e-9)
    assert cell.model.cam_fovy[cam] == pytest.approx(29.0)


def test_the_rig_has_21_keypoints_in_hand_tracking_order():
    cell = Workcell(load_layout("paper_arc"), left_hand=True)
    right, left = ([mujoco.mj_id2name(cell.model, mujoco.mjtObj.mjOBJ_SITE, int(i)) for i in ids] for ids in cell._keypoints)
    assert right == [f"human/kp_{k}" for k in KEYPOINTS]
    assert left == [f"human/left_kp_{k}" for k in KEYPOINTS]
    assert len(KEYPOINTS) == 21 and KEYPOINTS[0] == "wrist" and KEYPOINTS[4] == "thumb_tip"
    assert KEYPOINTS[8] == "index_tip" and KEYPOINTS[20] == "little_tip"


def test_unknown_names_list_what_exists():
    cell = Workcell(load_layout("paper_arc"))
    with pytest.raises(SceneError, match=r"no site named 'nope'.*'ur5/tool0'"):
        cell.id("site", "nope")


def test_bad_timestep_is_an_error():
    with pytest.raises(SceneError, match="timestep must be > 0"):
        build_model(load_layout("paper_arc"), timestep=0.0)
