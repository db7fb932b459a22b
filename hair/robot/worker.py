"""The worker's body as the safety layer guards it: the hands' keypoints, the forearms and the head,
from what an HMD measures (its pose and the hand keypoints) alone. Compiled with numba: the safety
layer asks at every HMD sample.

An HMD tracks the head and the hands, not the arms, so each forearm is inferred: the shoulder sits at a
fixed offset from the HMD in the head's heading, the elbow where a two-link arm (upper arm, forearm)
from that shoulder to the measured wrist bends down and out (:func:`shoulder` and :func:`elbow` are
their Python forms, which need no numba). The simulated worker has arms of its own
(:mod:`hair.sim.rig_arm`: the shoulder on the torso, the elbow's swivel drawn per run), so the judge checks
this model against a body it did not make.
"""

from __future__ import annotations

import math
import types
from typing import NamedTuple

import numba
import numpy as np

__all__ = [
    "FOREARM_M",
    "FOREARM_RADIUS_M",
    "FOREARM_SAMPLES",
    "HEAD_RADIUS_M",
    "PARTS",
    "UPPER_ARM_M",
    "UPPER_ARM_RADIUS_M",
    "BodyPoints",
    "elbow",
    "shoulder",
    "two_link_elbow",
]

UPPER_ARM_M = 0.30
FOREARM_M = 0.27
FOREARM_RADIUS_M = 0.045
"""Half the thickness of a forearm [m] (a 50th-percentile forearm is some 8-9 cm across)."""
UPPER_ARM_RADIUS_M = 0.05
"""Half the thickness of an upper arm [m] (some 10 cm across)."""
HEAD_RADIUS_M = 0.12
"""Radius of a sphere about the head's centre that holds the head and the HMD [m]."""
_SHOULDER = (-0.10, 0.19, -0.19)  # the left shoulder from the HMD, in the head's heading frame (x forward, y left)
_HEAD_CENTRE = (-0.09, 0.0, 0.0)  # the skull's centre behind the HMD
FOREARM_SAMPLES = 7
WRIST_KEYPOINT = 0


@numba.njit(cache=True)
def _offset(head, forward, x, y, z):
    """head + the offset (x forward, y left, z up) turned to the heading of ``forward`` (x if level)."""
    fx, fy = forward[0], forward[1]
    h = math.sqrt(fx * fx + fy * fy)
    c, s = (fx / h, fy / h) if h > 1e-9 else (1.0, 0.0)
    out = np.empty(3)
    out[0] = head[0] + c * x - s * y
    out[1] = head[1] + s * x + c * y
    out[2] = head[2] + z
    return out


@numba.njit(cache=True)
def _shoulder(head, forward, left):
    return _offset(head, forward, _SHOULDER[0], _SHOULDER[1] if left else -_SHOULDER[1], _SHOULDER[2])


@numba.njit(cache=True)
def _elbow(s, w, left):
    return _two_link(s, w, np.array([0.0, 0.5 if left else -0.5, -1.0]))  # the elbow hangs down, a little out


@numba.njit(cache=True)
def _two_link(s, w, out_dir):
    """The elbow of a two-link arm (upper arm, forearm) from shoulder ``s`` to wrist ``w``, bent towards
    ``out_dir``; on the line between them when the wrist is out of reach."""
    v = w - s
    length = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    if length < 1e-6:
        out = s.copy()
        out[2] -= UPPER_ARM_M
        return out
    u = v / length
    if length >= UPPER_ARM_M + FOREARM_M:
        return s + UPPER_ARM_M * u
    cos_a = min(max((UPPER_ARM_M**2 + length**2 - FOREARM_M**2) / (2 * UPPER_ARM_M * length), -1.0), 1.0)
    n = out_dir - (out_dir[0] * u[0] + out_dir[1] * u[1] + out_dir[2] * u[2]) * u
    nn = math.sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2])
    if nn < 1e-6:
        n = np.array([1.0, 0.0, 0.0]) - u[0] * u
        nn = math.sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2])
    return s + UPPER_ARM_M * (cos_a * u + (math.sqrt(1.0 - cos_a * cos_a) / nn) * n)


@numba.njit(cache=True)
def _hand_points(head, forward, keypoints, left, slack):
    n = keypoints.shape[0]
    pts = np.empty((n + FOREARM_SAMPLES, 3))
    radius = np.zeros(n + FOREARM_SAMPLES)
    pts[:n] = keypoints
    wrist = keypoints[WRIST_KEYPOINT].copy()
    e = _elbow(_shoulder(head, forward, left), wrist, left)
    d = e - wrist
    step = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) / (FOREARM_SAMPLES - 1)
    # Spheres this big about points this far apart hold the whole capsule between them; towards the elbow
    # they grow by up to ``slack``, as far as the true elbow may lie from the inferred one.
    r = math.sqrt(FOREARM_RADIUS_M**2 + (0.5 * step) ** 2)
    for k in range(FOREARM_SAMPLES):
        f = k / (FOREARM_SAMPLES - 1)
        pts[n + k] = wrist + f * d
        radius[n + k] = r + f * slack
    return pts, radius


@numba.njit(cache=True)
def _body(head, forward, keypoints, lefts, slack):
    """The head's centre, then each hand's :func:`_hand_points` (keypoints (H, 21, 3), lefts (H,); the
    forearm's spheres grown towards the elbow by up to ``slack``): the points, their radii, their part
    codes (0 head, 1 right, 2 left) and whether every input was finite, in one call."""
    finite = np.isfinite(head).all() and np.isfinite(forward).all() and np.isfinite(keypoints).all()
    per = keypoints.shape[1] + FOREARM_SAMPLES
    n = 1 + keypoints.shape[0] * per
    pts, rad, part = np.empty((n, 3)), np.empty(n), np.zeros(n, np.int64)
    pts[0] = _offset(head, forward, _HEAD_CENTRE[0], _HEAD_CENTRE[1], _HEAD_CENTRE[2])
    rad[0] = HEAD_RADIUS_M
    for h in range(keypoints.shape[0]):
        p, r = _hand_points(head, forward, keypoints[h], lefts[h], slack)
        a = 1 + h * per
        pts[a:a + per], rad[a:a + per] = p, r
        part[a:a + per] = 2 if lefts[h] else 1
    return pts, rad, part, finite


def _python(dispatcher, **callees):
    """The Python form of a compiled function, calling the Python forms ``callees`` of the compiled ones it
    calls: one source, run both ways. The simulator poses its worker with these once per sample, where the
    first use of numba in a process (half a second to load its compiled cache) costs more than a whole run
    of the paper's scenarios without an arm spends on the arithmetic."""
    f = dispatcher.py_func
    return types.FunctionType(f.__code__, {**f.__globals__, **callees}, f.__name__, f.__defaults__, f.__closure__)


_shoulder_py = _python(_shoulder, _offset=_offset.py_func)
_two_link_py = _python(_two_link)
_elbow_py = _python(_elbow, _two_link=_two_link_py)


def shoulder(head: np.ndarray, forward: np.ndarray, side: str) -> np.ndarray:
    """The ``side`` ("right" or "left") shoulder joint [m] from the HMD position and forward axis (the
    Python form of the layer's compiled one: no numba needed to pose a worker)."""
    return _shoulder_py(np.asarray(head, float), np.asarray(forward, float), side == "left")


def elbow(shoulder_pos: np.ndarray, wrist: np.ndarray, side: str) -> np.ndarray:
    """The elbow [m] of a two-link arm from ``shoulder_pos`` to ``wrist``, bent down and out (on the
    line between them when the wrist is out of reach)."""
    return _elbow_py(np.asarray(shoulder_pos, float), np.asarray(wrist, float), side == "left")


def two_link_elbow(shoulder_pos: np.ndarray, wrist: np.ndarray, out_dir: np.ndarray) -> np.ndarray:
    """The elbow [m] of a two-link arm from ``shoulder_pos`` to ``wrist`` bent towards ``out_dir`` (on the
    line between them when the wrist is out of reach): :func:`elbow` with a bend of the caller's."""
    return _two_link_py(np.asarray(shoulder_pos, float), np.asarray(wrist, float), np.asarray(out_dir, float))


PARTS = ("head", "right", "left")
"""Body part codes of :class:`BodyPoints` (``part`` holds indices into this)."""


class BodyPoints(NamedTuple):
    """Points on the worker with the radius of body about each [m] and the part each belongs to (an
    index into :data:`PARTS`)."""

    points: np.ndarray  # (n, 3)
    radius: np.ndarray  # (n,)
    part: np.ndarray  # (n,) int
