"""The length unit of a recording, read from the size of the person in it.

BVH has no unit field, and files come in millimetres (human-robot-animations), centimetres (Mixamo,
LAFAN1), inches, metres, or CMU's ASF units (1/0.45 inch): a file read in the wrong unit gives a worker
ten times too small, whose goals and reaches are nonsense. A skeleton's farthest joint from its root in the
rest pose is a body's reach, about the same in every pose and task: 0.76 m for human-robot-animations'
upper-body skeleton (root to hand), about 1 m for a full body (hips to toe or hand). So the unit is the one
of these that puts it nearest 0.85 m (neighbouring units differ by 2.2x or more, so both skeletons are
read right).

A unit given by hand, or the file's own, is checked on the motion: a standing worker's hand is a median
0.69-0.84 m from the head (the 29 human-robot-animations recordings, every task), a seated one's about 0.5
m; without a head, a hand's spread (the 90th percentile of its distance from its median point) is 0.27 m
for reaches across a table and up to 1.3 m for a worker walking about. Three times more or less than 0.65 m
(0.6 m for the spread) is worth a warning.
"""

from __future__ import annotations

import math

import numpy as np

from hair.errors import TraceFormatError
from hair.importers.motion import Motion

__all__ = ["SKELETON_REACH_M", "UNITS", "person_size", "size_warning", "unit_for"]

UNITS = {"metres": 1.0, "inches": 0.0254, "CMU's ASF units (1/0.45 inch)": 0.0254 / 0.45, "centimetres": 0.01,
         "millimetres": 0.001}
"""The units a recording may use, as factors to metres."""
SKELETON_REACH_M = 0.85
"""A skeleton's farthest joint from its root in the rest pose [m] (see the module)."""
TYPICAL = {"head-hand distance": 0.65, "hand spread": 0.6}
"""A person's size in metres by each measure of :func:`person_size` (see the module)."""


def unit_for(size: float, typical_m: float, source: str) -> tuple[float, str]:
    """(factor to metres, unit name) of the unit that makes ``size`` (the file's units) ``typical_m``."""
    if not (math.isfinite(size) and size > 0):
        raise TraceFormatError(f"{source}: the skeleton has no size ({size!r}) to read a unit from; give the "
                               "unit (--scale)")
    name = min(UNITS, key=lambda u: abs(math.log(size * UNITS[u] / typical_m)))
    return UNITS[name], name


def person_size(motion: Motion) -> tuple[float, str] | None:
    """The median head-hand distance [the motion's units], or the hands' spread where it has no head;
    None when no hand sample is tracked."""
    hands = list(motion.hands.values())
    if motion.head is not None:
        d = np.concatenate([np.linalg.norm(p - motion.head, axis=1) for p in hands])
        d = d[np.isfinite(d)]
        if d.size:
            return float(np.median(d)), "head-hand distance"
    spreads = [np.linalg.norm(q - np.median(q, axis=0), axis=1)
               for q in (p[np.isfinite(p).all(axis=1)] for p in hands) if q.shape[0]]
    if not spreads:
        return None
    return float(np.percentile(np.concatenate(spreads), 90)), "hand spread"


def size_warning(motion: Motion) -> str | None:
    """A warning when a motion in metres has a person 3x smaller or larger than usual (a wrong unit?)."""
    measured = person_size(motion)
    if measured is None:
        return None
    size, what = measured
    typical = TYPICAL[what]
    if size > 0 and abs(math.log(size / typical)) <= math.log(3.0):
        return None
    return (f"{motion.source}: the {what} is a median {size:.3g} m, a person's is about {typical} m: "
            "is the unit right? (--scale)")
