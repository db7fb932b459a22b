"""The simulated worker's own arms (hair.sim.rig_arm), apart from the safety layer's body model, and the
judge measuring them (hair.robot.judge.true_arms)."""

import math

import numpy as np
import pytest

from hair.robot.pfl import REGIONS, UPPER_ARM, point_regions
from hair.robot.worker import FOREARM_M, FOREARM_SAMPLES, UPPER_ARM_M, BodyPoints, elbow, shoulder
from hair.sim.rig_arm import RigArms

BODY = np.zeros(3)
WRIST = np.array([0.30, -0.25, 1.0])  # within reach of the right shoulder (0.51 m)


@pytest.mark.parametrize("swivel", [0.0, 30.0, 60.0])
def test_the_elbow_joins_links_of_the_arms_lengths(swivel):
    arm = RigArms(swivel).pose(BODY, 0.0, WRIST, "right")
    assert np.linalg.norm(arm.elbow - arm.shoulder) == pytest.approx(UPPER_ARM_M)
    assert np.linalg.norm(arm.wrist - arm.elbow) == pytest.approx(FOREARM_M)


def test_a_wider_swivel_holds_the_elbow_higher_and_further_out():
    low, high = (RigArms(s).pose(BODY, 0.0, WRIST, "right").elbow for s in (0.0, 60.0))
    assert high[2] > low[2] + 0.05  # the elbow rises as it swings out
    assert high[1] < low[1] - 0.05  # out, to the right (-y) of a right arm
    left = RigArms(60.0).pose(BODY, 0.0, WRIST * [1, -1, 1], "left").elbow
    np.testing.assert_allclose(left, high * [1, -1, 1], atol=1e-12)  # the left arm mirrors the right


def test_the_shoulder_turns_with_the_body_not_with_the_head():
    arms = RigArms(30.0)
    straight = arms.pose(BODY, 0.0, WRIST, "right").shoulder
    turned = arms.pose(BODY, math.pi / 2, WRIST, "right").shoulder
    np.testing.assert_allclose(turned[:2], [-straight[1], straight[0]], atol=1e-12)
    # The layer's model puts the shoulder under the HMD whichever way the head turns:
    head = np.array([0.05, 0.0, 1.55])
    np.testing.assert_allclose(shoulder(head, np.array([1.0, 0.0, 0.0]), "right"), straight, atol=1e-9)
    assert np.linalg.norm(shoulder(head, np.array([0.0, 1.0, 0.0]), "right") - straight) > 0.15


def test_out_of_reach_the_arm_is_straight_towards_the_wrist():
    far = np.array([1.2, -0.2, 1.0])
    arm = RigArms(30.0).pose(BODY, 0.0, far, "right")
    u = (far - arm.shoulder) / np.linalg.norm(far - arm.shoulder)
    np.testing.assert_allclose(arm.elbow, arm.shoulder + UPPER_ARM_M * u, atol=1e-12)


def test_the_rig_is_not_the_layers_model_unless_the_elbow_swivels_as_the_model_holds_it():
    """The layer's elbow hangs down and out at 27 degrees; a worker whose elbow is held at 50 has it
    some 8 cm away."""
    model = elbow(shoulder(np.array([0.05, 0.0, 1.55]), np.array([1.0, 0.0, 0.0]), "right"), WRIST, "right")
    assert np.linalg.norm(RigArms(26.57).pose(BODY, 0.0, WRIST, "right").elbow - model) < 0.005
    assert np.linalg.norm(RigArms(50.0).pose(BODY, 0.0, WRIST, "right").elbow - model) > 0.05


def test_the_judge_measures_the_true_forearm_and_upper_arm():
    from hair.robot.judge import true_arms

    n = 1 + 21 + FOREARM_SAMPLES
    body = BodyPoints(np.zeros((n, 3)), np.zeros(n), np.array([0] + [1] * (n - 1)))
    arm = RigArms(40.0).pose(BODY, 0.0, WRIST, "right")
    out, speed = true_arms(body, np.r_[1.6, np.full(n - 1, 2.0)], [arm])
    assert out.points.shape == (1 + 21 + 2 * FOREARM_SAMPLES, 3)
    np.testing.assert_allclose(out.points[22], arm.wrist)
    np.testing.assert_allclose(out.points[22 + FOREARM_SAMPLES - 1], arm.elbow)
    np.testing.assert_allclose(out.points[-1], arm.shoulder)
    assert (speed[1:] == 2.0).all()
    regions = point_regions(out.part)
    assert (regions[22 + FOREARM_SAMPLES:] == REGIONS.index(UPPER_ARM)).all()
    assert (regions[22:22 + FOREARM_SAMPLES] != REGIONS.index(UPPER_ARM)).all()


def test_the_layer_may_grow_its_forearm_towards_the_elbow_by_a_slack():
    from hair.robot.planning import JointLimits
    from hair.robot.safety import SafetyConfig, SafetyLayer

    kp = np.tile(WRIST, (21, 1)) + np.linspace(0.0, 0.05, 21)[:, None]
    radii = []
    for slack in (0.0, 0.1):
        layer = SafetyLayer(SafetyConfig(elbow_slack_m=slack), JointLimits(), 60.0, np.eye(4), ("right",))
        body, _ = layer.body(0.0, np.array([0.05, 0.0, 1.55]), np.array([1.0, 0.0, 0.0]), {"right": kp})
        radii.append(body.radius[-FOREARM_SAMPLES:])
    np.testing.assert_allclose(radii[1] - radii[0], np.linspace(0.0, 0.1, FOREARM_SAMPLES), atol=1e-12)
    with pytest.raises(Exception, match="elbow_slack_m"):
        SafetyConfig(elbow_slack_m=-0.1)


@pytest.mark.parametrize("bad", [-5.0, 120.0, float("nan"), "30", True])
def test_a_bad_elbow_swivel_is_refused_naming_it(bad):
    from hair.errors import InvalidInputError

    with pytest.raises(InvalidInputError, match="elbow swivel must lie in"):
        RigArms(bad)
