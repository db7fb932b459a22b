"""Each peer on tiny cases whose answer follows from its formula."""

import numpy as np
import pytest

from hair.errors import InvalidInputError
from hair.estimation.baselines import (
    AngleFilter,
    CostInference,
    GazeOnly,
    NearestGoal,
    commit,
)
from hair.types import Goal, Observation

A, B = Goal("a", [1.0, 0.0, 0.0]), Goal("b", [0.0, 1.0, 0.0])


def _line(points, dt=0.1, head=None, gaze=None):
    return [Observation(k * dt, p, head, gaze) for k, p in enumerate(points)]


def test_cost_inference_follows_dragan_and_srinivasa():
    beta = 5.0
    obs = _line([[0, 0, 0], [0.2, 0, 0], [0.4, 0, 0]])
    post = CostInference(beta=beta).posteriors([A, B], obs)
    # P(G) ∝ exp(-β (C + V_G(Q) - V_G(S))); C is common to both goals.
    q = np.array([0.4, 0, 0])
    va = np.linalg.norm(q - A.position) - 1.0
    vb = np.linalg.norm(q - B.position) - 1.0
    assert post[-1, 0] / post[-1, 1] == pytest.approx(np.exp(-beta * (va - vb)))
    np.testing.assert_allclose(post[0], [0.5, 0.5])


def test_angle_filter_step_likelihood_is_exp_kappa_cos():
    kappa = 2.0
    obs = _line([[0, 0, 0], [0.1, 0, 0]])  # towards A; B lies at 90 degrees (cos ~ 0.1 / 1.005)
    post = AngleFilter(kappa=kappa, switch=0.0, min_speed=0.01).posteriors([A, B], obs)
    to_b = B.position - np.array([0.1, 0, 0])
    cos_b = to_b @ [1, 0, 0] / np.linalg.norm(to_b)
    assert post[-1, 0] / post[-1, 1] == pytest.approx(np.exp(kappa * (1.0 - cos_b)))


def test_angle_filter_holds_its_belief_without_evidence():
    obs = _line([[0, 0, 0], [0.1, 0, 0], [0.1, 0, 0], [0.1, 0, 0]])
    post = AngleFilter(kappa=2.0, switch=0.1, min_speed=0.01).posteriors([A, B], obs)
    np.testing.assert_allclose(post[-1], post[1])


def test_angle_filter_with_gaze_adds_the_gaze_factor():
    obs = _line([[0, 0, 0]], head=[0, 0, 0], gaze=[1, 0, 0])
    post = AngleFilter(gaze=True, kappa_gaze=3.0, switch=0.0).posteriors([A, B], obs)
    assert post[0, 0] / post[0, 1] == pytest.approx(np.exp(3.0))


def test_nearest_goal_is_a_softmax_of_distance():
    post = NearestGoal(tau=0.5).posteriors([A, B], _line([[0.8, 0, 0]]))
    da, db = 0.2, np.hypot(0.8, 1.0)
    assert post[0, 0] / post[0, 1] == pytest.approx(np.exp((db - da) / 0.5))


def test_gaze_only_follows_the_gaze_and_is_uniform_without_it():
    post = GazeOnly(kappa=4.0).posteriors([A, B], _line([[0, 0, 0]], head=[0, 0, 0], gaze=[1, 0, 0]))
    assert post[0, 0] / post[0, 1] == pytest.approx(np.exp(4.0))
    np.testing.assert_allclose(GazeOnly().posteriors([A, B], _line([[0, 0, 0]]))[0], [0.5, 0.5])


def test_commit_names_a_goal_only_past_the_threshold():
    post = np.array([[0.6, 0.4], [0.8, 0.2], [0.3, 0.7]])
    assert commit(post, ["a", "b"], 0.7) == ["unknown", "a", "b"]
    with pytest.raises(InvalidInputError, match="threshold"):
        commit(post, ["a", "b"], 0.0)


@pytest.mark.parametrize("peer, kwargs, fragment", [
    (CostInference, dict(beta=0), "beta must be a finite number > 0, got 0"),
    (AngleFilter, dict(switch=1.0), "switch must lie in"),
    (NearestGoal, dict(tau=-1), "tau must be a finite number > 0, got -1"),
    (GazeOnly, dict(kappa=float("nan")), "kappa must be a finite number > 0, got nan"),
    (CostInference, dict(hand_tau=-0.1), "hand_tau must be a finite number >= 0, got -0.1"),
    (AngleFilter, dict(hand_tau=float("inf")), "hand_tau must be a finite number >= 0, got inf"),
])
def test_bad_peer_parameters_are_rejected(peer, kwargs, fragment):
    with pytest.raises(InvalidInputError, match=fragment):
        peer(**kwargs)


def test_hand_low_pass_is_a_first_order_lag_that_restarts_after_a_loss():
    from hair.estimation.baselines import _low_pass

    t = np.arange(6) * 0.1
    hand = np.array([[0, 0, 0], [1, 0, 0], [1, 0, 0], [np.nan] * 3, [5, 0, 0], [5, 0, 0]], dtype=float)
    out = _low_pass(t, hand, 0.1)
    w = 1 - np.exp(-1.0)
    assert out[1, 0] == pytest.approx(w) and out[2, 0] == pytest.approx(w + w * (1 - w))
    assert np.isnan(out[3, 0]) and out[4, 0] == 5.0  # restarts where the hand reappears
    assert _low_pass(t, hand, 0.0) is hand


def test_low_passed_cost_inference_jitters_less_on_a_noisy_reach():
    rng = np.random.default_rng(3)
    clean = np.linspace([0, 0, 0], [0.8, 0.1, 0], 40)
    obs = _line(clean + rng.normal(0, 0.02, clean.shape), dt=1 / 60)
    goals = [A, B, Goal("c", [0.6, 0.6, 0.0])]
    raw = CostInference(beta=10.0).posteriors(goals, obs)[:, 0]
    smooth = CostInference(beta=10.0, hand_tau=0.05).posteriors(goals, obs)[:, 0]
    jitter = lambda p: np.abs(np.diff(p)).sum()
    assert jitter(smooth) < 0.6 * jitter(raw)
