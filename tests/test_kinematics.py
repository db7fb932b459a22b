"""Pinocchio IK for the arm's goal poses, checked in MuJoCo."""

import mujoco
import numpy as np
import pytest

from hair.robot.kinematics import ArmKinematics, IKError, downward_rotation
from hair.robot.ur5 import HOME_QPOS
from hair.sim.layout import layout_names, load_layout
from hair.sim.workcell import Workcell


@pytest.fixture(scope="module", params=layout_names())
def cell(request):
    return Workcell(load_layout(request.param))


def _kin(cell):
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = cell.mount_rot, cell.mount_pos
    return ArmKinematics(T)


def test_forward_kinematics_matches_mujoco_on_the_mount(cell):
    kin = _kin(cell)
    np.testing.assert_allclose(kin.tool_pose(HOME_QPOS).translation, cell.tool_position(), atol=1e-9)


def test_ik_reaches_every_goal_pose_within_a_millimetre_in_mujoco(cell):
    kin = _kin(cell)
    data = mujoco.MjData(cell.model)
    for obj in cell.layout.objects:
        target = np.array(obj.grasp_point) + [0.0, 0.0, 0.10]
        rot = downward_rotation(target - cell.mount_pos)
        res = kin.ik(target, rot, q0=HOME_QPOS)
        assert np.all(res.q >= kin.lower) and np.all(res.q <= kin.upper)
        data.qpos[cell.arm_qpos] = res.q
        mujoco.mj_kinematics(cell.model, data)
        site = cell.id("site", "ur5/tool0")
        assert np.linalg.norm(data.site_xpos[site] - target) < 1e-3
        z_tool = data.site_xmat[site].reshape(3, 3)[:, 2]
        assert z_tool @ [0, 0, -1] > 0.9999  # pointing down
        # The home branch, not folded over (the base may turn: shared_bench's feeders lie behind it).
        assert np.linalg.norm((res.q - HOME_QPOS)[1:]) < 3.0


def test_an_unreachable_pose_is_an_error_with_its_residual(cell):
    kin = _kin(cell)
    far = cell.mount_pos + [2.0, 0.0, 0.3]
    with pytest.raises(IKError, match=r"best residual \d+\.\d+ mm"):
        kin.ik(far, downward_rotation(far - cell.mount_pos), restarts=2)


def test_downward_rotation_is_a_rotation_pointing_down():
    rot = downward_rotation(np.array([0.3, -0.4, 5.0]))
    np.testing.assert_allclose(rot @ rot.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(rot) == pytest.approx(1.0)
    np.testing.assert_allclose(rot[:, 2], [0, 0, -1])
    np.testing.assert_allclose(rot[:, 0], [0.6, -0.8, 0.0])
