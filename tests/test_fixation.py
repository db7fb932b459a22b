import math

import numpy as np
import pytest

from hair.estimation.fixation import GazeMotion


def _turning(omega: float, rate: float, duration: float, scale: float = 1.0):
    """(t, gaze) of a gaze turning about the vertical at ``omega`` rad/s."""
    t = np.arange(0.0, duration, 1.0 / rate)
    return [(float(s), (scale * math.cos(omega * s), scale * math.sin(omega * s), 0.0)) for s in t]


@pytest.mark.parametrize("rate", [20, 60, 90])
def test_the_speed_of_a_turning_gaze_is_its_angular_rate(rate):
    speed = GazeMotion(0.16)
    for t, g in _turning(1.5, rate, 0.5):
        speed.push(t, g)
    # The slope of a unit vector turning at omega has length omega (less a chord's worth over 0.16 s).
    assert speed.speed() == pytest.approx(1.5, rel=0.01)


def test_a_resting_gaze_has_no_speed_and_the_length_of_the_gaze_vector_does_not_matter():
    rest, scaled = GazeMotion(0.16), GazeMotion(0.16)
    for k in range(10):
        rest.push(k / 60, (0.0, 1.0, 0.0))
    assert rest.speed() == pytest.approx(0.0, abs=1e-12)
    for (t, g), (_, g3) in zip(_turning(0.8, 60, 0.3), _turning(0.8, 60, 0.3, scale=3.0)):
        scaled.push(t, g3)
        rest.push(t + 1.0, g)
    assert scaled.speed() == pytest.approx(rest.speed())


def test_too_few_samples_in_the_window_is_no_speed_at_all():
    speed = GazeMotion(0.1)
    assert speed.speed() == math.inf
    speed.push(0.0, (1.0, 0.0, 0.0))
    assert speed.speed() == math.inf
    speed.push(0.05, (1.0, 0.0, 0.0))
    assert speed.speed() == pytest.approx(0.0, abs=1e-12)
    # Samples without gaze move the window on: after 0.2 s of none, the old samples are gone.
    speed.push(0.25, None)
    assert speed.speed() == math.inf
    speed.push(1.0, (1.0, 0.0, 0.0))
    assert speed.speed() == math.inf


def test_a_turning_gaze_is_extrapolated_along_its_turn():
    motion = GazeMotion(0.16)
    samples = _turning(1.5, 60, 0.5)
    for t, g in samples:
        motion.push(t, g)
    t_last = samples[-1][0]
    # 0.1 s ahead at 1.5 rad/s: 0.15 rad further round (the chord's shortening is a second-order term).
    ahead = motion.ahead(0.1)
    angle = math.atan2(ahead[1], ahead[0])
    assert angle == pytest.approx(1.5 * t_last + 0.15, abs=0.01)
    assert math.hypot(*ahead) == pytest.approx(1.0)
    assert motion.ahead(0.0) == pytest.approx(samples[-1][1])
    assert GazeMotion(0.16).ahead(0.1) is None  # no samples, no velocity
