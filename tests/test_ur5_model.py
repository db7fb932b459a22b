"""The MuJoCo arm and the Pinocchio model come from the same URDF and must agree."""

from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from hair.robot import ARM_JOINTS, HOME_QPOS, pinocchio_model

ROBOT = Path(__file__).resolve().parents[1] / "robots" / "ur5"


@pytest.fixture(scope="module")
def mj():
    model = mujoco.MjModel.from_xml_path(str(ROBOT / "ur5.xml"))
    return model, mujoco.MjData(model)


def test_tool0_site_matches_pinocchio_at_random_configurations(mj):
    model, data = mj
    pm = pinocchio_model()
    pd = pm.createData()
    frame = pm.getFrameId("tool0")
    site = model.site("tool0").id
    assert list(pm.names)[1:] == list(ARM_JOINTS)
    assert [model.joint(i).name for i in range(model.njnt)] == list(ARM_JOINTS)
    rng = np.random.default_rng(2024)
    lo, hi = model.jnt_range[:, 0], model.jnt_range[:, 1]
    for _ in range(100):
        q = rng.uniform(lo, hi)
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        pin.framesForwardKinematics(pm, pd, q)
        pose = pd.oMf[frame]
        assert np.abs(data.site_xpos[site] - pose.translation).max() < 1e-6
        rot = data.site_xmat[site].reshape(3, 3)
        assert np.linalg.norm(pin.log3(pose.rotation.T @ rot)) < 1e-6


@pytest.mark.parametrize("xml", ["ur5.xml", "scene.xml"])
def test_robot_files_load_and_step_without_warnings(xml):
    model = mujoco.MjModel.from_xml_path(str(ROBOT / xml))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    for _ in range(500):
        mujoco.mj_step(model, data)
    assert all(w.number == 0 for w in data.warning)
    # Position actuators with gravity compensation hold the home pose.
    assert np.abs(data.qpos - HOME_QPOS).max() < 1e-3


def test_arm_has_one_actuator_per_joint_and_both_geom_classes(mj):
    model, _ = mj
    assert [model.actuator(i).name for i in range(model.nu)] == list(ARM_JOINTS)
    groups = {int(model.geom_group[i]) for i in range(model.ngeom)}
    assert {2, 3} <= groups
    visual = [i for i in range(model.ngeom) if model.geom_group[i] == 2]
    assert all(model.geom_contype[i] == 0 and model.geom_conaffinity[i] == 0 for i in visual)
