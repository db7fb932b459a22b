"""PointingCalibration: a person's yaw/pitch gain and offset, fitted in closed form from a few pointings."""

import math

import numpy as np
import pytest

from hair.errors import InvalidInputError
from hair.estimation.actions import PointingCalibration, pointed_goal

EYE = np.array([0.0, 0.0, 1.6])


def _turned(d: np.ndarray, yaw: float, pitch: float, gain: float = 1.0, ref: float = 0.0) -> np.ndarray:
    y, p = math.atan2(d[1], d[0]), math.atan2(d[2], math.hypot(d[0], d[1]))
    y = ref + gain * (y - ref) + yaw
    p = p + pitch
    return np.array([math.cos(p) * math.cos(y), math.cos(p) * math.sin(y), math.sin(p)])


def _rays(targets: np.ndarray, yaw: float, pitch: float, gain: float = 1.0, noise_deg: float = 0.0, seed: int = 0):
    rng = np.random.default_rng(seed)
    out = []
    for t in targets:
        d = (t - EYE) / np.linalg.norm(t - EYE)
        d = _turned(d, yaw + rng.normal(0, math.radians(noise_deg)), pitch + rng.normal(0, math.radians(noise_deg)), gain)
        out.append([EYE, d])
    return np.array(out)


def _angle(ray: np.ndarray, target: np.ndarray) -> float:
    to = (target - ray[0]) / np.linalg.norm(target - ray[0])
    return math.degrees(math.acos(np.clip(ray[1] @ to, -1, 1)))


TARGETS = np.array([[1.0, y, z] for y, z in ((-0.6, 0.9), (-0.3, 1.2), (0.0, 0.8), (0.3, 1.3), (0.6, 1.0))])
HELD_OUT = np.array([[1.2, y, z] for y in np.linspace(-0.7, 0.7, 6) for z in (0.8, 1.1, 1.4)])


def test_five_pointings_recover_a_persons_offset_and_every_later_ray_lands_on_its_target():
    yaw, pitch = math.radians(4.0), math.radians(-3.0)
    cal = PointingCalibration.fit(_rays(TARGETS, yaw, pitch), TARGETS)
    assert cal.yaw_offset == pytest.approx(-yaw, abs=1e-6) and cal.pitch_offset == pytest.approx(-pitch, abs=1e-6)
    before = [_angle(r, t) for r, t in zip(_rays(HELD_OUT, yaw, pitch), HELD_OUT)]
    after = [_angle(cal.correct(r), t) for r, t in zip(_rays(HELD_OUT, yaw, pitch), HELD_OUT)]
    assert min(before) > 3.0 and max(after) < 0.1


def test_a_gain_is_fitted_where_the_pointings_spread():
    rays = _rays(TARGETS, 0.0, 0.0, gain=1.3)
    cal = PointingCalibration.fit(rays, TARGETS)
    assert cal.yaw_gain == pytest.approx(1 / 1.3, rel=0.02)
    assert max(_angle(cal.correct(r), t) for r, t in zip(_rays(HELD_OUT, 0.0, 0.0, gain=1.3), HELD_OUT)) < 0.6


def test_with_scatter_the_calibrated_rays_name_more_goals():
    yaw, pitch = math.radians(6.0), math.radians(-4.0)
    goals = {f"g{k}": t for k, t in enumerate(HELD_OUT)}
    cal = PointingCalibration.fit(_rays(TARGETS, yaw, pitch, noise_deg=1.0, seed=1), TARGETS)
    test = _rays(HELD_OUT, yaw, pitch, noise_deg=1.0, seed=2)
    named = sum(pointed_goal(r, goals, 9.0) == f"g{k}" for k, r in enumerate(test))
    corrected = sum(pointed_goal(cal.correct(r), goals, 9.0) == f"g{k}" for k, r in enumerate(test))
    assert corrected > named


def test_one_pointing_fits_the_offset_alone_and_the_default_corrects_nothing():
    cal = PointingCalibration.fit(_rays(TARGETS[:1], 0.05, 0.02), TARGETS[:1])
    assert cal.yaw_gain == cal.pitch_gain == 1.0 and cal.yaw_offset == pytest.approx(-0.05, abs=1e-6)
    ray = _rays(HELD_OUT[:1], 0.1, 0.1)[0]
    assert np.allclose(PointingCalibration().correct(ray), ray) and not PointingCalibration().correct(ray).flags.writeable


@pytest.mark.parametrize("rays, targets, match", [
    (np.zeros((3, 3)), np.zeros((3, 3)), "rays must have shape"),
    (np.zeros((2, 2, 3)), np.zeros((3, 3)), "targets must have shape \\(2, 3\\)"),
    (np.full((1, 2, 3), np.nan), np.zeros((1, 3)), "must be finite"),
    (np.array([[[0, 0, 0], [1, 0, 0]]]), np.zeros((1, 3)), "a target away from its origin"),
])
def test_malformed_pointings_are_refused_by_name(rays, targets, match):
    with pytest.raises(InvalidInputError, match=match):
        PointingCalibration.fit(rays, targets)
    with pytest.raises(InvalidInputError, match="yaw_gain must lie in"):
        PointingCalibration(yaw_gain=5.0)
