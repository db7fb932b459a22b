"""Motion validation (how well a hand step heads for each goal) and gaze validation.

All functions are batched over samples: ``prev`` and ``cur`` have shape (n, 3), goals shape (g, 3), and
the result shape (n, g). The estimator calls them with n = 1 online and with the whole trace in ``run``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Literal

import numpy as np

__all__ = [
    "CIRCLE_POINTS",
    "NEUTRAL",
    "Validation",
    "circle_validation",
    "circle_validation_one",
    "gaze_validation",
    "gaze_validation_one",
    "motion_validation",
    "motion_validation_one",
    "nearest_two",
    "sphere_validation",
    "sphere_validation_one",
]

Validation = Literal["circle", "sphere"]

CIRCLE_POINTS = 32
"""Points on the paper's horizontal circle around the previous hand position."""

NEUTRAL = 0.5
"""Motion validation where the ratio carries no information (max distance equals min distance)."""



def _ratio(d_max: np.ndarray, d_min: np.ndarray, d: np.ndarray) -> np.ndarray:
    """(max - d) / (max - min), clipped to [0, 1]; NEUTRAL where max == min."""
    span = d_max - d_min
    flat = span <= 1e-12
    with np.errstate(divide="ignore", invalid="ignore"):
        m = (d_max - d) / np.where(flat, 1.0, span)
    return np.where(flat, NEUTRAL, np.clip(m, 0.0, 1.0))


def _circle_extremes(rx, ry, xp):
    """Max and min over the 32 circle points of cos θ_i rx + sin θ_i ry = ρ cos(θ_i - φ).

    The max is at the point nearest φ = atan2(ry, rx), the min at the point nearest φ + π: O(1) per
    goal instead of 32 evaluations, and exactly the discrete extremes of the paper's 32 points.
    ``xp`` is ``numpy`` or ``math`` so the batched and the single-update form share this formula.
    """
    rho = xp.hypot(rx, ry)
    phi = xp.atan2(ry, rx) if xp is math else np.arctan2(ry, rx)
    step = 2.0 * math.pi / CIRCLE_POINTS
    near = (round if xp is math else np.rint)(phi / step) * step
    far = (round if xp is math else np.rint)((phi + math.pi) / step) * step
    return rho * xp.cos(near - phi), rho * xp.cos(far - phi)


def circle_validation(prev: np.ndarray, cur: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """The paper's motion validation on 32 points of a horizontal circle.

    The circle has centre ``prev`` and radius r = |cur - prev| in the world's horizontal plane;
    |p_i - o|^2 = |l' - o|^2 + r^2 + 2 r (cos θ_i (l' - o)_x + sin θ_i (l' - o)_y). The ratio leaves
    [0, 1] when the hand moves vertically; it is clipped (docs/design.md, step 2).

    Args:
        prev: Previous update's hand positions l' [m]. Shape (n, 3).
        cur: Current hand positions l [m]. Shape (n, 3).
        goals: Goal positions o [m]. Shape (g, 3).

    Returns:
        m in [0, 1]. Shape (n, g).
    """
    r = np.linalg.norm(cur - prev, axis=1)[:, None]  # (n, 1)
    rel = prev[:, None, :] - goals[None, :, :]  # (n, g, 3): l' - o
    base = (rel * rel).sum(axis=2) + r * r
    hi, lo = _circle_extremes(rel[:, :, 0], rel[:, :, 1], np)
    d_max = np.sqrt(np.maximum(base + 2.0 * r * hi, 0.0))
    d_min = np.sqrt(np.maximum(base + 2.0 * r * lo, 0.0))
    d = np.linalg.norm(cur[:, None, :] - goals[None, :, :], axis=2)
    return _ratio(d_max, d_min, d)


def sphere_validation(prev: np.ndarray, cur: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """Exact motion validation over the whole sphere of radius r around ``prev``.

    max = |l' - o| + r and min = ||l' - o| - r|, so the ratio always lies in [0, 1] and costs O(g).
    Shapes as in :func:`circle_validation`.
    """
    r = np.linalg.norm(cur - prev, axis=1)[:, None]
    d_prev = np.linalg.norm(prev[:, None, :] - goals[None, :, :], axis=2)
    d = np.linalg.norm(cur[:, None, :] - goals[None, :, :], axis=2)
    return _ratio(d_prev + r, np.abs(d_prev - r), d)


def motion_validation(
    prev: np.ndarray, cur: np.ndarray, goals: np.ndarray, method: Validation
) -> np.ndarray:
    """Dispatch to :func:`circle_validation` or :func:`sphere_validation`. Shape (n, g)."""
    if method == "circle":
        return circle_validation(prev, cur, goals)
    return sphere_validation(prev, cur, goals)


def gaze_validation(head: np.ndarray, gaze: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """Gaze validation s_j = max(0, f · (o_j - h) / |o_j - h|).

    Args:
        head: HMD positions h [m]. Shape (n, 3); rows of NaN where no gaze is given.
        gaze: HMD forward unit vectors f. Shape (n, 3); rows of NaN where no gaze is given.
        goals: Goal positions. Shape (g, 3).

    Returns:
        s in [0, 1]; 1 where no gaze is given, and for a goal at the HMD position itself. Shape (n, g).
    """
    to_goal = goals[None, :, :] - head[:, None, :]  # (n, g, 3)
    dist = np.linalg.norm(to_goal, axis=2)
    with np.errstate(divide="ignore", invalid="ignore"):
        cos = np.einsum("ngk,nk->ng", to_goal, gaze) / dist
    s = np.maximum(cos, 0.0)
    return np.where(np.isnan(s) | (dist <= 1e-12), 1.0, s)


# -- single-update forms ----------------------------------------------------------------------------
# The online update handles one sample with a few goals; on Python floats it is several times faster
# than the batched numpy forms above, whose per-call overhead dominates at n = 1. Both forms compute the
# same quantities; tests/test_validation.py checks they agree.

Point = tuple[float, float, float]


def _ratio_one(d_max: float, d_min: float, d: float) -> float:
    span = d_max - d_min
    if span <= 1e-12:
        return NEUTRAL
    m = (d_max - d) / span
    return 0.0 if m < 0.0 else min(m, 1.0)


def circle_validation_one(prev: Point, cur: Point, goals: Sequence[Point]) -> list[float]:
    """:func:`circle_validation` for one update; goals as a sequence of (x, y, z)."""
    px, py, pz = prev
    cx, cy, cz = cur
    r = math.hypot(cx - px, cy - py, cz - pz)
    out = []
    for ox, oy, oz in goals:
        rx, ry, rz = px - ox, py - oy, pz - oz
        base = rx * rx + ry * ry + rz * rz + r * r
        hi, lo = _circle_extremes(rx, ry, math)
        d_max = math.sqrt(max(base + 2.0 * r * hi, 0.0))
        d_min = math.sqrt(max(base + 2.0 * r * lo, 0.0))
        out.append(_ratio_one(d_max, d_min, math.hypot(cx - ox, cy - oy, cz - oz)))
    return out


def sphere_validation_one(prev: Point, cur: Point, goals: Sequence[Point]) -> list[float]:
    """:func:`sphere_validation` for one update; goals as a sequence of (x, y, z)."""
    px, py, pz = prev
    cx, cy, cz = cur
    r = math.hypot(cx - px, cy - py, cz - pz)
    out = []
    for ox, oy, oz in goals:
        d_prev = math.hypot(px - ox, py - oy, pz - oz)
        out.append(_ratio_one(d_prev + r, abs(d_prev - r), math.hypot(cx - ox, cy - oy, cz - oz)))
    return out


def gaze_validation_one(head: Point | None, gaze: Point | None, goals: Sequence[Point]) -> list[float]:
    """:func:`gaze_validation` for one update; 1 for every goal when ``head`` is None."""
    if head is None or gaze is None:
        return [1.0] * len(goals)
    hx, hy, hz = head
    fx, fy, fz = gaze
    out = []
    for ox, oy, oz in goals:
        tx, ty, tz = ox - hx, oy - hy, oz - hz
        dist = math.hypot(tx, ty, tz)
        if dist <= 1e-12:
            out.append(1.0)
            continue
        c = (tx * fx + ty * fy + tz * fz) / dist
        out.append(max(0.0, c))
    return out


def motion_validation_one(prev: Point, cur: Point, goals: Sequence[Point], method: Validation) -> list[float]:
    """:func:`motion_validation` for one update."""
    if method == "circle":
        return circle_validation_one(prev, cur, goals)
    return sphere_validation_one(prev, cur, goals)


def nearest_two(hand: tuple[float, float, float], points: Sequence[tuple[float, float, float]]) -> tuple[int, float, float]:
    """The index of the point nearest ``hand``, its distance and the next nearest one's (inf where there is
    none), in one pass: the at-goal test of every sample."""
    hx, hy, hz = hand
    k, best, second = -1, math.inf, math.inf
    for j, (x, y, z) in enumerate(points):
        d = math.hypot(hx - x, hy - y, hz - z)
        if d < best:
            k, best, second = j, d, best
        elif d < second:
            second = d
    return k, best, second
