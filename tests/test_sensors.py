"""The HMD's sensors and the hand rig read as an HMD would: seeded noise, dropouts, the palm point."""

import numpy as np
import pytest

from hair.errors import InvalidInputError
from hair.human.hand import HAND_POSES, palm_point
from hair.sim.layout import load_layout
from hair.sim.script import Script
from hair.sim.sensors import HmdSensors, SensorConfig
from hair.sim.workcell import Workcell


@pytest.fixture(scope="module")
def cell():
    return Workcell(load_layout("paper_arc"))


def _posed(cell, pose="open", t=0.0):
    s = Script(cell.layout)
    s.reach("cube", 1.0).hand_pose(pose, 0.5)
    state = s.build().state(t)
    cell.reset()
    cell.pose_human(state, forward=True)
    return state


def test_the_palm_point_is_the_hand_bodys_origin_whatever_the_fingers_do(cell):
    for pose in HAND_POSES:
        state = _posed(cell, pose, t=0.6)
        cell.step(300)  # the fingers settle into the pose
        np.testing.assert_allclose(palm_point(cell.keypoints()), state.hand_pos, atol=1e-9)


def test_grasp_brings_the_fingertips_to_the_palm(cell):
    def tip_spread(pose):
        _posed(cell, pose, t=1.5)
        cell.step(400)
        kp = cell.keypoints()
        return np.linalg.norm(kp[[8, 12, 16, 20]] - palm_point(kp), axis=1).mean()

    assert tip_spread("grasp") < tip_spread("open") - 0.02


def test_the_stop_pose_points_the_fingers_up(cell):
    _posed(cell, "stop", t=1.5)
    cell.step(400)
    kp = cell.keypoints()
    assert kp[12, 2] - kp[0, 2] > 0.1  # middle fingertip well above the wrist


def test_noise_is_deterministic_for_a_seed_and_has_the_configured_spread(cell):
    cfg = SensorConfig(hand_noise_m=0.003, head_noise_m=0.002)
    _posed(cell)
    a = [HmdSensors(cfg, np.random.default_rng(7)).read(0.0, cell, {"right": True}) for _ in range(2)]
    np.testing.assert_array_equal(a[0].keypoints["right"], a[1].keypoints["right"])
    sensors = HmdSensors(cfg, np.random.default_rng(8))
    samples = np.array([sensors.read(0.0, cell, {"right": True}).keypoints["right"] for _ in range(2000)])
    assert samples.std(axis=0).mean() == pytest.approx(0.003, rel=0.05)


def test_lost_tracking_and_dropouts_give_no_hand(cell):
    _posed(cell)
    sensors = HmdSensors(SensorConfig(dropout=0.3), np.random.default_rng(1))
    assert sensors.read(0.0, cell, {"right": False}).observation.hand is None
    lost = [sensors.read(0.0, cell, {"right": True}).keypoints["right"] is None for _ in range(2000)]
    assert np.mean(lost) == pytest.approx(0.3, abs=0.03)


def test_without_gaze_the_estimator_gets_no_hmd_pose(cell):
    _posed(cell)
    obs = HmdSensors(SensorConfig(gaze=False), np.random.default_rng(1)).read(0.0, cell, {"right": True}).observation
    assert obs.head is None and obs.gaze is None and obs.hand is not None


@pytest.mark.parametrize("kwargs", [dict(rate_hz=0), dict(hand_noise_m=-1), dict(dropout=1.5), dict(gaze_noise_rad=float("nan"))])
def test_bad_sensor_settings_are_rejected(kwargs):
    with pytest.raises(InvalidInputError):
        SensorConfig(**kwargs)


def test_hand_latency_delivers_where_the_hand_was_that_long_before(cell):
    """hand_latency_s: the keypoints of each sample are the true ones 45 ms earlier, interpolated between
    the HMD's samples; the head pose is not delayed."""
    cfg = SensorConfig(hand_noise_m=0.0, head_noise_m=0.0, gaze_noise_rad=0.0, hand_latency_s=0.045)
    late, now = HmdSensors(cfg, np.random.default_rng(0)), HmdSensors(SensorConfig(hand_noise_m=0.0), np.random.default_rng(0))
    s = Script(cell.layout)
    s.reach("cube", 1.0)
    motion = s.build()
    truth, got = {}, {}
    for k in range(40):
        t = k / 60
        cell.pose_human(motion.state(t), forward=True)
        truth[k] = now.read(t, cell, {"right": True}).keypoints["right"]
        got[k] = late.read(t, cell, {"right": True})
    k = 30  # 0.5 s: 45 ms before lies between samples 27 (0.45 s) and 28 (0.4667 s), 0.3 of the way
    expected = truth[27] + 0.3 * (truth[28] - truth[27])
    np.testing.assert_allclose(got[k].keypoints["right"], expected, atol=1e-9)
    assert np.linalg.norm(got[k].keypoints["right"] - truth[k]) > 0.01  # the hand moves: late is elsewhere
    with pytest.raises(InvalidInputError, match="hand_latency_s"):
        SensorConfig(hand_latency_s=-0.01)
