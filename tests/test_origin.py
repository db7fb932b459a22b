"""Evidence from where the reach started (``kappa_origin``, hair.estimation.direction.Origin)."""

import math

import numpy as np
import pytest

from hair.estimation import GoalEstimator
from hair.estimation.direction import Origin, Trail
from hair.estimation.metrics import lock_fraction, wrong_commit
from hair.types import Goal, Observation

REST = np.array([0.2, -0.35, 0.8])
RING = [Goal(f"g{k}", tuple(REST + 0.4 * np.array([math.cos(a), math.sin(a), 0.0])))
        for k, a in enumerate(np.radians(np.linspace(-75.0, 75.0, 6) + 60.0))]


def _follow(origin: Origin, trail: Trail, points, goals, dt=0.05):
    """Feed points at 20 Hz; the summed evidence per goal and the last snapshot."""
    total = np.zeros(len(goals))
    for k, p in enumerate(points):
        trail.push(k * dt, tuple(p))
        if not origin.follow(k * dt, tuple(p), trail):
            total += origin.evidence(tuple(p), goals, True, None)
    return total, np.array(origin._last)


def _reach(goal, rest=REST, t0=0.4, duration=1.0, rate=20.0, hold=0.3):
    t = np.arange(0.0, t0 + duration + hold, 1.0 / rate)
    s = np.clip((t - t0) / duration, 0.0, 1.0)
    s = s**3 * (10 + s * (-15 + 6 * s))
    hand = rest + s[:, None] * (np.array(goal.position) - rest)
    return [Observation(float(tk), h) for tk, h in zip(t, hand)], int(np.searchsorted(t, t0))


def test_a_reach_brings_its_current_snapshot_once_whatever_the_path():
    goals = [g.position for g in RING]
    path = [REST + [0.01 * k, 0.012 * k, 0.0] for k in range(12)] + [REST + [0.12 - 0.01 * k, 0.144, 0.0] for k in range(8)]
    total, snap = _follow(Origin(100.0, 0.02, 0.0, math.inf, False), Trail(0.3), path, goals)
    np.testing.assert_allclose(total, snap, atol=1e-12)  # the path turned: what it took early it gave back
    assert total.min() < -1.0


def test_a_goal_far_off_the_line_loses_at_most_the_cap():
    goals = [g.position for g in RING]
    path = [REST - [0.02 * k, 0.0, 0.0] for k in range(10)]  # away from every goal
    total, _ = _follow(Origin(100.0, 0.02, 0.0, 4.0, False), Trail(0.3), path, goals)
    assert total.min() >= -4.0 - 1e-12
    assert np.allclose(total, -4.0)  # all equally far off: no goal favoured


def test_a_rest_moves_the_origin():
    origin, trail = Origin(100.0, 0.1, 0.0, math.inf, False), Trail(0.3)
    moving = [REST + [0.05 * k, 0.0, 0.0] for k in range(5)]  # 1 m/s to REST + 0.2 x, then a rest there
    for k, p in enumerate(moving + [REST + [0.2, 0.0, 0.0]] * 10):
        trail.push(0.05 * k, tuple(p))
        origin.follow(0.05 * k, tuple(p), trail)
        if k == 4:
            assert origin._point == pytest.approx(tuple(REST))  # on the move: the reach's start
    assert origin._point == pytest.approx(tuple(REST + [0.2, 0.0, 0.0]))


def test_the_evidence_leaves_out_samples_with_gaze_unless_asked():
    origin = Origin(100.0, 0.02, 0.0, math.inf, False)
    trail = Trail(0.3)
    goals = [g.position for g in RING]
    for k in range(5):
        p = tuple(REST + [0.02 * k, 0.0, 0.0])
        trail.push(0.05 * k, p)
        if not origin.follow(0.05 * k, p, trail):
            assert origin.evidence(p, goals, False, [1.0] * 6) == [1.0] * 6


@pytest.mark.parametrize("truth", range(6))
def test_a_reach_from_a_rest_is_named_sooner_and_never_wrongly(truth):
    goal = RING[truth]
    obs, start = _reach(goal)
    seqs = {}
    for label, kappa in (("with", 100.0), ("without", 0.0)):
        est = GoalEstimator(RING, "hair", kappa_origin=kappa)
        seqs[label] = [est.update(o).state for o in obs][start:]
    assert not wrong_commit(seqs["with"], goal.id)
    assert seqs["with"][-1] == goal.id
    assert lock_fraction(seqs["with"], goal.id) < lock_fraction(seqs["without"], goal.id)


@pytest.mark.parametrize("params", [{"kappa_dir": 5.0, "dir_min_m": 0.01}, {"kappa_origin": 100.0}])
def test_run_equals_update_with_the_direction_evidence_on_a_paper_like_preset(params):
    """``run`` vectorises only what does not depend on the hand's recent path; with direction or origin
    evidence it takes the per-sample path (it ignored both before)."""
    obs, _ = _reach(RING[2])
    a = GoalEstimator(RING, "paper", emission="likelihood", **params).run(obs)
    b = GoalEstimator(RING, "paper", emission="likelihood", **params)
    np.testing.assert_allclose([e.probs for e in a], [b.update(o).probs for o in obs], atol=1e-12)

