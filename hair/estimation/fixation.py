"""How fast the gaze turns, over a short window: tells a fixation (the head at rest on a target) from a
sweep past one.

A velocity threshold identifies fixations in eye and head tracking (I-VT; Salvucci and Goldberg, 2000,
"Identifying fixations and saccades in eye-tracking protocols", ETRA). Differencing two samples with a
couple of degrees of noise is far too noisy for that at 60 to 90 Hz, so the speed here is the
least-squares slope of the unit gaze vector over the last ``window`` seconds: its noise falls with the
window's length and sample count, at the price of lagging the head by about half the window.
"""

from __future__ import annotations

import math
from collections import deque

__all__ = ["GazeSpeed"]


class GazeSpeed:
    """The gaze's angular speed [rad/s] over the last ``window`` seconds of samples: the length of the
    least-squares slope of the unit gaze vector against time (inf with fewer than two samples, e.g.
    right after the gaze was lost). O(window x rate) per query, O(1) per sample."""

    def __init__(self, window: float) -> None:
        self.window = window
        self._samples: deque[tuple[float, float, float, float]] = deque()

    def push(self, t: float, gaze: tuple[float, float, float] | None) -> None:
        """Record the sample at time ``t`` (None: no gaze, only the window moves on)."""
        samples = self._samples
        while samples and samples[0][0] <= t - self.window - 1e-9:
            samples.popleft()
        if gaze is not None:
            n = math.hypot(*gaze)
            samples.append((t, gaze[0] / n, gaze[1] / n, gaze[2] / n))

    def speed(self) -> float:
        samples = self._samples
        n = len(samples)
        if n < 2:
            return math.inf
        t0 = sum(s[0] for s in samples) / n
        var = sum((s[0] - t0) ** 2 for s in samples)
        if var <= 0.0:
            return math.inf
        slope = [sum((s[0] - t0) * s[k] for s in samples) / var for k in (1, 2, 3)]
        return math.hypot(*slope)
