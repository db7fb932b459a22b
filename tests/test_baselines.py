"""Each peer on tiny cases whose answer follows from its formula."""

import numpy as np
import pytest

from hair.errors import InvalidInputError
from hair.estimation.baselines import AngleFilter, CostInference, GazeOnly, NearestGoal, commit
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


@pytest.mark.parametrize("peer, kwargs", [(CostInference, dict(beta=0)), (AngleFilter, dict(switch=1.0)),
                                          (NearestGoal, dict(tau=-1)), (GazeOnly, dict(kappa=float("nan")))])
def test_bad_peer_parameters_are_rejected(peer, kwargs):
    with pytest.raises(InvalidInputError):
        peer(**kwargs)
