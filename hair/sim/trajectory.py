"""Time tracks for the scripted worker: piecewise minimum-jerk interpolation of vectors.

A human reach follows the minimum-jerk profile (Flash & Hogan 1985): s(τ) = 10τ³ - 15τ⁴ + 6τ⁵, whose
speed is bell-shaped. A curved reach passes through a via point on a quadratic Bézier path.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass, field

import numpy as np

__all__ = ["Track", "min_jerk"]


def min_jerk(tau: float) -> float:
    """Minimum-jerk progress in [0, 1] for normalised time tau (clipped to [0, 1])."""
    tau = 0.0 if tau < 0.0 else min(tau, 1.0)
    return tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau))


@dataclass(frozen=True)
class _Segment:
    t0: float
    t1: float
    start: np.ndarray
    end: np.ndarray
    control: np.ndarray | None  # Bézier control point of a curved segment


@dataclass
class Track:
    """A vector-valued function of time: constant ``initial`` until the first segment, then minimum-jerk
    moves between held values. Segments are added in time order and must not overlap."""

    initial: np.ndarray
    normalise: bool = False  # unit vectors (gaze directions): renormalise the interpolated value
    _segments: list[_Segment] = field(default_factory=list)
    _starts: list[float] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.initial = np.asarray(self.initial, dtype=float)

    @property
    def end_time(self) -> float:
        return self._segments[-1].t1 if self._segments else 0.0

    def final(self) -> np.ndarray:
        """The value after the last segment."""
        return self._segments[-1].end if self._segments else self.initial

    def move(self, t0: float, t1: float, end, via=None) -> None:
        """Move from the current final value to ``end`` over [t0, t1], through ``via`` if given."""
        if t0 < self.end_time - 1e-9:
            raise ValueError(f"segment starting at {t0} overlaps the previous one ending at {self.end_time}")
        if not t1 > t0:
            raise ValueError(f"a move needs a positive duration, got [{t0}, {t1}]")
        start, end = self.final(), np.asarray(end, dtype=float)
        control = None
        if via is not None:
            control = 2.0 * np.asarray(via, dtype=float) - 0.5 * (start + end)  # B(1/2) = via
        self._segments.append(_Segment(t0, t1, start, end, control))
        self._starts.append(t0)

    def __call__(self, t: float) -> np.ndarray:
        k = bisect.bisect_right(self._starts, t) - 1
        if k < 0:
            return self.initial
        seg = self._segments[k]
        if t >= seg.t1:
            return seg.end
        s = min_jerk((t - seg.t0) / (seg.t1 - seg.t0))
        if seg.control is None:
            value = seg.start + (seg.end - seg.start) * s
        else:
            value = (1 - s) ** 2 * seg.start + 2 * (1 - s) * s * seg.control + s * s * seg.end
        if self.normalise:
            norm = float(np.linalg.norm(value))
            value = value / norm if norm > 1e-9 else seg.start  # opposite directions: no midpoint
        return value
