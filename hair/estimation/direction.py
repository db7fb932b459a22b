"""Direction evidence (parameter ``kappa_dir`` of the ``likelihood`` emission): how well the hand's
displacement over the last ``dir_window`` seconds heads for each goal.

The paper's validation reads one step (from the previous update, ``min_step`` away); a real hand's steps
scatter by the tracker's noise and the hand's own tremor, while its displacement over a few tenths of a
second points where the reach goes. Evidence per update: kappa_dir (cos θ_j - 1), θ_j the angle between
that displacement and the direction from where the hand was then to goal j; nothing while the
displacement is shorter than ``dir_min_m`` (a resting or barely moving hand has no direction).
:func:`hair.estimation.compiled.direction` is the compiled form.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence

__all__ = ["Trail"]

Point = tuple[float, float, float]


class Trail:
    """The hand's samples of the last ``window`` seconds: the newest, and as the oldest the latest one at
    least ``window`` old. A tracking loss empties it."""

    def __init__(self, window: float) -> None:
        self.window = window
        self._samples: deque[tuple[float, Point]] = deque()

    def clear(self) -> None:
        self._samples.clear()

    def push(self, t: float, point: Point) -> None:
        samples = self._samples
        samples.append((t, point))
        while len(samples) > 1 and t - samples[1][0] >= self.window:
            samples.popleft()

    def evidence(self, hand: Point, goals: Sequence[Point], kappa: float, min_m: float, planar: bool,
                 extra: list[float] | None) -> list[float] | None:
        """``extra`` (per-goal log-evidence, or None) plus the direction evidence of ``hand``."""
        a = self._samples[0][1]
        dx, dy, dz = hand[0] - a[0], hand[1] - a[1], 0.0 if planar else hand[2] - a[2]
        length = math.sqrt(dx * dx + dy * dy + dz * dz)
        if length < min_m or length <= 1e-12:
            return extra
        out = list(extra) if extra is not None else [0.0] * len(goals)
        for j, (x, y, z) in enumerate(goals):
            gx, gy, gz = x - a[0], y - a[1], 0.0 if planar else z - a[2]
            n = math.sqrt(gx * gx + gy * gy + gz * gz)
            out[j] += kappa * ((dx * gx + dy * gy + dz * gz) / (length * n) - 1.0) if n > 1e-12 else 0.0
        return out
