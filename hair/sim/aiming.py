"""How the scripted worker's hand points (issue 36): the palm point that puts the index fingertip on a line
from the eyes, and the scatter of real pointing about that line. :meth:`hair.sim.script.Script.point_at`
and :meth:`~hair.sim.script.Script.reaim` use them."""

from __future__ import annotations

import math

import numpy as np

from hair.human.hand import FINGERS, PALM_CENTRE, POINT_WRIST_PITCH
from hair.sim.frames import yaw_pitch_matrix
from hair.sim.motion import HAND_PITCH, MIRROR, SHOULDER

__all__ = ["INDEX_TIP", "palm_for_tip", "scattered"]

_INDEX = FINGERS[1]
INDEX_TIP = np.array(_INDEX.base) - np.array(PALM_CENTRE) + sum(_INDEX.lengths) * yaw_pitch_matrix(_INDEX.yaw, _INDEX.pitch)[:, 0]
"""The straight index fingertip in the hand frame, from the palm point (the point pose's index)."""


def scattered(direction: np.ndarray, scale: float, rng: np.random.Generator) -> np.ndarray:
    """``direction`` (unit) turned by a Rayleigh-distributed angle of scale ``scale`` [rad] about a
    uniformly drawn axis across it: the spread of real pointing about the eye-finger line."""
    angle = float(rng.rayleigh(scale))
    side = np.cross(direction, [0.0, 0.0, 1.0])
    side = side / (np.linalg.norm(side) or 1.0)
    up = np.cross(side, direction)
    phi = float(rng.uniform(0.0, 2.0 * math.pi))
    across = math.cos(phi) * side + math.sin(phi) * up
    return math.cos(angle) * direction + math.sin(angle) * across


def palm_for_tip(tip_b: np.ndarray, hand: str) -> np.ndarray:
    """The palm point (body frame) that puts the straight index fingertip at ``tip_b``. The hand's
    turn follows where the palm is (yawed as the shoulder sees the palm, pitched down by HAND_PITCH and
    the point pose's wrist, as HumanState poses it), so the yaw ψ must satisfy ψ = the palm's bearing
    from the shoulder: of its solutions (found on a 2-degree grid, refined by bisection), the one
    nearest the fingertip's own bearing (the arm held out towards the target)."""
    mirror = MIRROR if hand == "left" else np.ones(3)
    offset, shoulder = INDEX_TIP * mirror, SHOULDER * mirror
    pitch = HAND_PITCH + POINT_WRIST_PITCH

    def palm(yaw: float) -> np.ndarray:
        return tip_b - yaw_pitch_matrix(yaw, pitch) @ offset

    def gap(yaw: float) -> float:
        rel = palm(yaw) - shoulder
        return (math.atan2(rel[1], rel[0]) - yaw + math.pi) % (2.0 * math.pi) - math.pi

    grid = np.radians(np.arange(-180.0, 180.0, 2.0))
    roots = []
    for lo, hi in zip(grid, np.r_[grid[1:], grid[0] + 2.0 * math.pi]):
        g_lo, g_hi = gap(lo), gap(hi)
        if g_lo == 0.0 or (g_lo < 0.0 < g_hi) or (g_hi < 0.0 < g_lo):
            if abs(g_lo - g_hi) > math.pi:  # the wrap of the bearing, not a solution
                continue
            for _ in range(40):
                mid = 0.5 * (lo + hi)
                if (gap(mid) < 0.0) == (g_lo < 0.0):
                    lo, g_lo = mid, gap(mid)
                else:
                    hi = mid
            roots.append(0.5 * (lo + hi))
    rel = tip_b - shoulder
    bearing = math.atan2(rel[1], rel[0])
    best = min(roots, key=lambda y: abs((y - bearing + math.pi) % (2.0 * math.pi) - math.pi), default=bearing)
    return palm(best)
