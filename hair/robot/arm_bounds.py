"""Cheap upper bounds of the arm's motion for the safety layer (:mod:`hair.robot.safety`): any point's speed
and its path over a stop from the joints' speeds and levers, and the longest path of a capsule end over a
stop, compiled (numba): the layer tries them before the exact terms."""

from __future__ import annotations

import math

import numba

__all__ = ["arm_bounds", "stop_path"]


@numba.njit(cache=True)
def arm_bounds(q, dq, ddq, next_q, period, lever, jerk, t_s):
    """Upper bounds of any arm point's speed (sum over joints of the speed, now or over the next period,
    times the lever) and of its path over a stop of ``t_s`` (each joint's peak speed, raised by what
    its acceleration adds before the jerk limit turns it, times ``t_s`` times the lever)."""
    v = 0.0
    s = 0.0
    for j in range(q.shape[0]):
        speed = max(abs(dq[j]), abs(next_q[j] - q[j]) / period)
        v += speed * lever[j]
        s += (abs(dq[j]) + ddq[j] * ddq[j] / (2.0 * jerk[j])) * t_s * lever[j]
    return v, s


@numba.njit(cache=True)
def stop_path(a, b, am, bm, ae, be):
    """The longest path over now -> middle -> end of any capsule end."""
    out = 0.0
    for k in range(a.shape[0]):
        for p0, p1, p2 in ((a[k], am[k], ae[k]), (b[k], bm[k], be[k])):
            d1 = math.sqrt((p1[0] - p0[0]) ** 2 + (p1[1] - p0[1]) ** 2 + (p1[2] - p0[2]) ** 2)
            d2 = math.sqrt((p2[0] - p1[0]) ** 2 + (p2[1] - p1[1]) ** 2 + (p2[2] - p1[2]) ** 2)
            out = max(out, d1 + d2)
    return out
