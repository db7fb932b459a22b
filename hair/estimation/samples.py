"""Traces of observations as arrays: what the compiled kernel reads (times, hand, head and gaze points)."""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np

from hair.types import Observation

__all__ = ["trace_arrays"]

_MISSING = np.full(3, np.nan)


def _points(rows: list) -> np.ndarray:
    """Points (None: missing) as an (n, 3) array, NaN rows where missing."""
    return np.concatenate([_MISSING if row is None else row for row in rows]).reshape(-1, 3) if rows else np.zeros((0, 3))


def trace_arrays(traces: list[Sequence[Observation]]) -> list[tuple[np.ndarray, ...]]:
    """Each trace's times (n,) and hand, head and gaze points (n, 3; NaN where missing), read in one pass
    over all the samples and cut per trace (views)."""
    obs = [o for trace in traces for o in trace]
    t = np.fromiter((o.t for o in obs), float, len(obs))
    hand, head, gaze = _points([o.hand for o in obs]), _points([o.head for o in obs]), _points([o.gaze for o in obs])
    cuts = np.cumsum([0, *(len(trace) for trace in traces)])
    return [(t[a:b], hand[a:b], head[a:b], gaze[a:b]) for a, b in itertools.pairwise(cuts)]
