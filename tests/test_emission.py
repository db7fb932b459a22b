import math

import numpy as np
import pytest

from hair.estimation.emission import emission, emission_one, margin


def test_goal_branch_hand_computed():
    v = np.array([[0.9, 0.4, 0.1]])
    b = emission(v, np.array([0.8]))[0]
    raw = np.array([math.tanh(0.9), math.tanh(0.4), math.tanh(0.1), math.tanh(1 - 0.5), 0.0])
    np.testing.assert_allclose(b, raw / raw.sum())
    assert b[-1] == 0.0


def test_irrational_branch_hand_computed():
    v = np.array([[0.2, 0.1, 0.0]])
    b = emission(v, np.array([0.3]))[0]
    raw = np.array([0, 0, 0, math.tanh(0.1), math.tanh(0.7)])
    np.testing.assert_allclose(b, raw / raw.sum())


def test_branch_switches_strictly_above_threshold():
    v = np.array([[0.5, 0.5]])
    assert emission(v, np.array([0.5]))[0, 0] == 0.0  # φ = 0.5 is not > 0.5
    assert emission(v, np.array([0.5000001]))[0, 0] > 0.0


def test_margin_single_goal_is_its_value_and_zero_goals_is_zero():
    assert margin(np.array([[0.7]]))[0] == 0.7
    assert margin(np.zeros((2, 0))).tolist() == [0.0, 0.0]
    assert margin(np.array([[0.2, 0.9, 0.5]]))[0] == pytest.approx(0.4)


def test_zero_goals_emit_only_unknown_and_irrational():
    b = emission(np.zeros((1, 0)), np.array([0.0]))[0]
    assert b.shape == (2,)
    assert b.sum() == pytest.approx(1.0)


def test_single_form_equals_batched_form(rng):
    v = rng.uniform(size=(300, 4))
    phi = rng.uniform(size=300)
    expect = emission(v, phi)
    got = np.array([emission_one(row, p) for row, p in zip(v.tolist(), phi.tolist())])
    np.testing.assert_allclose(got, expect, atol=1e-15)


def test_likelihood_emission_hand_computed():
    from hair.estimation.emission import likelihood_emission, likelihood_emission_one

    m = np.array([[1.0, 0.8, 0.5]])
    s = np.array([[1.0, 0.9, 1.0]])
    b = likelihood_emission(m, s, np.array([0.9]), 0.5, kappa=2.0, kappa_gaze=10.0, unknown_margin=3.0)[0]
    goal = np.array([0.0, 2 * -0.2 + 10 * -0.1, 2 * -0.5])
    gap = 0.0 - max(goal[1], goal[2])  # best minus second best, below the margin
    raw = np.r_[np.exp(goal), np.exp(-min(gap, 3.0)), 0.0]
    np.testing.assert_allclose(b, raw / raw.sum())
    np.testing.assert_allclose(likelihood_emission_one(m[0], s[0], 0.9, 0.5, 2.0, 10.0, 3.0), b)
    # Two goals the update cannot tell apart: unknown is as likely as either.
    tie = likelihood_emission(np.array([[1.0, 1.0]]), np.ones((1, 2)), np.array([0.9]), 0.5, 2.0, 10.0, 3.0)[0]
    assert tie[0] == pytest.approx(tie[2])


def test_gaze_cone_makes_unknown_as_likely_as_a_goal_that_far_off_the_gaze():
    from hair.estimation.emission import likelihood_emission, likelihood_emission_one

    kappa, kappa_gaze, cone = 2.0, 100.0, 0.05
    # The gaze 0.1 rad from goal 0 and 0.2 rad from goal 1 (both outside the cone), the motion fitting both.
    m = np.array([[1.0, 0.9]])
    s = np.cos(np.array([[0.1, 0.2]]))
    b = likelihood_emission(m, s, np.array([0.9]), 0.5, kappa, kappa_gaze, 3.0, gaze_cone=cone)[0]
    goal = kappa * (m[0] - 1) + kappa_gaze * (s[0] - 1)
    unknown = kappa * 0.0 + kappa_gaze * (np.cos(cone) - 1)  # the best motion fit, the gaze cone off the gaze
    raw = np.exp(np.r_[goal, unknown, -np.inf] - unknown)
    np.testing.assert_allclose(b, raw / raw.sum())
    assert b[2] > b[0] > b[1]
    np.testing.assert_allclose(likelihood_emission_one(m[0], s[0], 0.9, 0.5, kappa, kappa_gaze, 3.0, gaze_cone=cone), b)
    # Inside the cone the goal looked at leads unknown, by the difference of the two angles' cosines.
    inside = np.cos(np.array([[0.01, 0.2]]))
    on = likelihood_emission(m, inside, np.array([0.9]), 0.5, kappa, kappa_gaze, 3.0, gaze_cone=cone)[0]
    assert on[0] > on[2] > on[1]
    assert np.log(on[0] / on[2]) == pytest.approx(kappa_gaze * (np.cos(0.01) - np.cos(cone)))
    # Without a gaze (s all 1) the cone does not apply.
    none = np.ones((1, 2))
    np.testing.assert_allclose(likelihood_emission(m, none, np.array([0.9]), 0.5, kappa, kappa_gaze, 3.0, gaze_cone=cone),
                               likelihood_emission(m, none, np.array([0.9]), 0.5, kappa, kappa_gaze, 3.0))


def test_gaze_cone_is_validated():
    from hair.errors import InvalidInputError
    from hair.estimation.presets import resolve_params

    with pytest.raises(InvalidInputError, match="gaze_cone must be a finite number >= 0, got -0.1"):
        resolve_params("hair", gaze_cone=-0.1)
    with pytest.raises(InvalidInputError, match="gaze_cone needs emission='likelihood'"):
        resolve_params("paper", gaze_cone=0.1)
    assert resolve_params("hair", gaze_cone="0.08").gaze_cone == 0.08
