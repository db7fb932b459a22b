"""Where the gaze is heading: its angular velocity over a short window, and the direction it will point
at a short lead ahead, to tell a head coming to rest on a goal from one sweeping past it.

A head turn to a target is a smooth, bell-shaped movement that decelerates onto the target, so the
gaze extrapolated a few tens of milliseconds ahead at its current angular velocity already lies on the
target while the head is still turning, and lies past a neighbour the head sweeps over on its way
(a velocity-based reading, as in I-VT fixation identification; Salvucci and Goldberg, 2000,
"Identifying fixations and saccades in eye-tracking protocols", ETRA). Differencing two samples with a
couple of degrees of head-pose noise is far too noisy for this at 60 to 90 Hz, so the velocity is the
least-squares slope of the unit gaze vector over the last ``window`` seconds: its noise falls with the
window's length and sample count.
"""

from __future__ import annotations

import math
from collections import deque

__all__ = ["GazeMotion"]

Vector = tuple[float, float, float]


class GazeMotion:
    """The gaze's recent motion: the least-squares slope of the unit gaze vector against time over the
    last ``window`` seconds of samples. O(window x rate) per query, O(1) memory per sample."""

    def __init__(self, window: float) -> None:
        self.window = window
        self._samples: deque[tuple[float, float, float, float]] = deque()
        self._velocity: Vector | None = None
        self._fresh = False  # whether _velocity is that of the samples now in the window

    def push(self, t: float, gaze: Vector | None) -> None:
        """Record the sample at time ``t`` (None: no gaze, only the window moves on)."""
        samples = self._samples
        while samples and samples[0][0] <= t - self.window - 1e-9:
            samples.popleft()
        if gaze is not None:
            n = math.hypot(*gaze)
            samples.append((t, gaze[0] / n, gaze[1] / n, gaze[2] / n))
        self._fresh = False

    def velocity(self) -> Vector | None:
        """The slope of the unit gaze vector [1/s] (its length is the angular speed in rad/s); None with
        fewer than two samples in the window (e.g. right after the gaze was lost). Computed once per sample."""
        if not self._fresh:
            self._velocity, self._fresh = self._slope(), True
        return self._velocity

    def _slope(self) -> Vector | None:
        """The least-squares slope, in one pass (times taken from the newest sample's, so they stay small)."""
        samples = self._samples
        n = len(samples)
        if n < 2:
            return None
        t_ref = samples[-1][0]
        st = stt = sx = sy = sz = stx = sty = stz = 0.0
        for t, x, y, z in samples:
            d = t - t_ref
            st += d
            stt += d * d
            sx += x
            sy += y
            sz += z
            stx += d * x
            sty += d * y
            stz += d * z
        mean = st / n
        var = stt - mean * st
        if var <= 0.0:
            return None
        return (stx - mean * sx) / var, (sty - mean * sy) / var, (stz - mean * sz) / var

    def speed(self) -> float:
        """The angular speed [rad/s]; inf without a velocity."""
        v = self.velocity()
        return math.inf if v is None else math.hypot(*v)

    def ahead(self, lead: float) -> Vector | None:
        """The unit direction the gaze points at ``lead`` seconds after its latest sample, extrapolated at
        its velocity; None without a velocity."""
        v = self.velocity()
        if v is None:
            return None
        _, x, y, z = self._samples[-1]
        x, y, z = x + lead * v[0], y + lead * v[1], z + lead * v[2]
        n = math.hypot(x, y, z)
        return None if n <= 1e-12 else (x / n, y / n, z / n)
