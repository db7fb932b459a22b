import numpy as np
import pytest

from hair.estimation.validation import (
    NEUTRAL,
    circle_validation,
    circle_validation_one,
    gaze_validation,
    gaze_validation_one,
    sphere_validation,
    sphere_validation_one,
)


def _one(fn, prev, cur, goals):
    return fn(np.array([prev], float), np.array([cur], float), np.array(goals, float))[0]


def test_sphere_validation_hand_computed():
    # l' = origin, step r = 0.1 along +x. Goal A at (1, 0, 0): |l'-o| = 1, max 1.1, min 0.9, d = 0.9 -> 1.
    # Goal B at (-1, 0, 0): d = 1.1 -> 0. Goal C at (0, 1, 0): d = sqrt(1.01) -> (1.1 - 1.004988) / 0.2.
    goals = [[1, 0, 0], [-1, 0, 0], [0, 1, 0]]
    m = _one(sphere_validation, [0, 0, 0], [0.1, 0, 0], goals)
    assert m == pytest.approx([1.0, 0.0, (1.1 - np.sqrt(1.01)) / 0.2])


def test_circle_validation_hand_computed():
    # Horizontal step of 0.1 towards a goal 1 m away: the circle's points at θ = 0 and π are the
    # extremes exactly, so the paper's ratio is 1 for the goal ahead and 0 for the goal behind.
    goals = [[1, 0, 0], [-1, 0, 0]]
    m = _one(circle_validation, [0, 0, 0], [0.1, 0, 0], goals)
    assert m == pytest.approx([1.0, 0.0])


def test_circle_validation_clips_vertical_motion_to_unit_interval():
    # Moving straight down onto a goal below: the horizontal circle never gets that close, the raw
    # ratio exceeds 1 and is clipped.
    m = _one(circle_validation, [0.3, 0, 1.0], [0.3, 0, 0.9], [[0.5, 0, 0.0]])
    assert m[0] == 1.0


def test_validation_is_neutral_where_extremes_coincide():
    # A goal straight above l' is equidistant from every circle point; l' on the goal for the sphere.
    assert _one(circle_validation, [0, 0, 0], [0.1, 0, 0], [[0, 0, 1]])[0] == NEUTRAL
    assert _one(sphere_validation, [0, 0, 0], [0.1, 0, 0], [[0, 0, 0]])[0] == NEUTRAL


def test_sphere_ratio_stays_in_unit_interval(rng):
    prev = rng.normal(size=(500, 3))
    cur = prev + rng.normal(scale=0.05, size=(500, 3))
    m = sphere_validation(prev, cur, rng.normal(size=(7, 3)))
    assert np.all((m >= 0.0) & (m <= 1.0))


def test_circle_and_sphere_agree_for_horizontal_motion(rng):
    # For horizontal motion with goals in the hand's plane, the circle's extremes are the sphere's,
    # up to the 32-point discretisation of the circle: the extreme points can be missed by at most
    # half the angular step, so |D - D_exact| <= r (1 - cos(pi/32)).
    prev = np.c_[rng.uniform(-1, 1, (300, 2)), np.zeros(300)]
    step = np.c_[rng.normal(size=(300, 2)), np.zeros(300)]
    step *= rng.uniform(0.005, 0.05, (300, 1)) / np.linalg.norm(step, axis=1, keepdims=True)
    goals = np.c_[rng.uniform(-1, 1, (5, 2)), np.zeros(5)]
    far = np.linalg.norm(prev[:, None, :] - goals[None], axis=2) > 0.2  # the bound assumes |l' - o| >> r
    circle = circle_validation(prev, prev + step, goals)[far]
    sphere = sphere_validation(prev, prev + step, goals)[far]
    # Ratio error from an extreme off by e on a span of 2r is at most about 2 e / (2 r).
    bound = 2 * (1 - np.cos(np.pi / 32)) + 1e-9
    assert np.max(np.abs(circle - sphere)) <= bound
    assert np.max(np.abs(circle - sphere)) > 0  # the discretisation is really there


def test_gaze_validation_hand_computed():
    head, gaze = np.array([[0, 0, 0]], float), np.array([[1, 0, 0]], float)
    goals = np.array([[2, 0, 0], [1, 1, 0], [-1, 0, 0], [0, 0, 0]], float)
    s = gaze_validation(head, gaze, goals)[0]
    # ahead: 1; 45 degrees: cos = 1/sqrt(2); behind: max(0, -1) = 0; at the HMD itself: 1.
    assert s == pytest.approx([1.0, 1 / np.sqrt(2), 0.0, 1.0])


def test_gaze_validation_is_one_without_gaze():
    nan = np.full((2, 3), np.nan)
    assert np.all(gaze_validation(nan, nan, np.eye(3)) == 1.0)
    assert gaze_validation_one(None, None, [(1, 0, 0)] * 3) == [1.0, 1.0, 1.0]


@pytest.mark.parametrize(
    "batched, single",
    [(circle_validation, circle_validation_one), (sphere_validation, sphere_validation_one)],
)
def test_single_update_forms_equal_batched_forms(rng, batched, single):
    prev = rng.normal(size=(200, 3))
    cur = prev + rng.normal(scale=0.03, size=(200, 3))
    goals = rng.normal(size=(4, 3))
    expect = batched(prev, cur, goals)
    points = [tuple(g) for g in goals.tolist()]
    got = np.array([single(tuple(p), tuple(c), points) for p, c in zip(prev.tolist(), cur.tolist())])
    np.testing.assert_allclose(got, expect, atol=1e-12)


def test_single_gaze_form_equals_batched_form(rng):
    head = rng.normal(size=(100, 3))
    gaze = rng.normal(size=(100, 3))
    gaze /= np.linalg.norm(gaze, axis=1, keepdims=True)
    goals = rng.normal(size=(5, 3))
    expect = gaze_validation(head, gaze, goals)
    points = [tuple(g) for g in goals.tolist()]
    got = np.array([gaze_validation_one(tuple(h), tuple(f), points) for h, f in zip(head.tolist(), gaze.tolist())])
    np.testing.assert_allclose(got, expect, atol=1e-12)


def test_circle_validation_equals_brute_force_over_the_32_points(rng):
    # Reference: the paper's formula evaluated literally on 32 points p_i = l' + r(cos θ_i, sin θ_i, 0).
    prev = rng.normal(size=(100, 3))
    cur = prev + rng.normal(scale=0.05, size=(100, 3))
    goals = rng.normal(size=(4, 3))
    theta = 2 * np.pi * np.arange(32) / 32
    ring = np.stack([np.cos(theta), np.sin(theta), np.zeros(32)], axis=1)
    r = np.linalg.norm(cur - prev, axis=1)
    points = prev[:, None, :] + r[:, None, None] * ring[None]  # (n, 32, 3)
    dist = np.linalg.norm(points[:, :, None, :] - goals[None, None], axis=3)  # (n, 32, g)
    d = np.linalg.norm(cur[:, None, :] - goals[None], axis=2)
    expect = np.clip((dist.max(1) - d) / (dist.max(1) - dist.min(1)), 0, 1)
    np.testing.assert_allclose(circle_validation(prev, cur, goals), expect, atol=1e-9)
