"""Timelines of estimates and the measures of docs/design.md ("Measuring an estimator")."""

from __future__ import annotations

import statistics
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from hair.types import IRRATIONAL, UNKNOWN, Estimate

__all__ = [
    "Segment",
    "estimate_segments",
    "lock_fraction",
    "remove_blips",
    "score_reaches",
    "state_segments",
    "wrong_commit",
]


class Segment(NamedTuple):
    """A run of samples with one state, from the first sample's time to the next segment's start."""

    t_start: float
    t_end: float
    state: str


def state_segments(times: Sequence[float], states: Sequence[str]) -> list[Segment]:
    """Collapse a per-sample state sequence into segments; the last one ends at the last sample."""
    out: list[Segment] = []
    for t, s in zip(times, states):
        if out and out[-1].state == s:
            continue
        if out:
            out[-1] = out[-1]._replace(t_end=t)
        out.append(Segment(t, t, s))
    if out:
        out[-1] = out[-1]._replace(t_end=times[-1])
    return out


def estimate_segments(estimates: Sequence[Estimate]) -> list[Segment]:
    """:func:`state_segments` of a list of Estimates."""
    return state_segments([e.t for e in estimates], [e.state for e in estimates])


def remove_blips(segments: Sequence[Segment], min_duration: float) -> list[Segment]:
    """Drop segments shorter than ``min_duration`` [s] (absorbed by their predecessor) and merge the
    neighbours that become equal. The first segment always stays."""
    out: list[Segment] = []
    for seg in segments:
        if out and (seg.t_end - seg.t_start < min_duration or seg.state == out[-1].state):
            out[-1] = out[-1]._replace(t_end=seg.t_end)
            continue
        out.append(seg)
    return out


def lock_fraction(states: Sequence[str], truth: str) -> float:
    """Earliest fraction of the reach from which the estimate stays on ``truth`` to the end (1.0 when
    the last sample is not ``truth``)."""
    n = len(states)
    if n == 0 or states[-1] != truth:
        return 1.0
    k = n - 1
    while k > 0 and states[k - 1] == truth:
        k -= 1
    return k / n


def wrong_commit(states: Sequence[str], truth: str) -> bool:
    """Whether any sample names a goal other than ``truth`` (unknown and irrational do not count)."""
    return any(s not in (truth, UNKNOWN, IRRATIONAL) for s in states)


def score_reaches(times: list[float], states: list[str], reaches) -> list[dict[str, Any]]:
    """Per reach with a true goal: the final estimate, the lock fraction and whether it wrongly
    committed, over the samples of the hand's motion (docs/design.md, "Measuring an estimator").

    ``reaches``: anything with ``goal`` (None: not scored), ``t_start`` and ``t_end`` [s], e.g. the
    scripted reaches of a run or the :class:`hair.trace.LabelledReach` es of a reaches file."""
    out = []
    t = np.asarray(times)
    for reach in reaches:
        if reach.goal is None:
            continue
        idx = np.flatnonzero((t >= reach.t_start - 1e-9) & (t <= reach.t_end + 1e-9))
        seq = [states[i] for i in idx]
        out.append({
            "goal": reach.goal,
            "t_start": round(reach.t_start, 6),
            "t_end": round(reach.t_end, 6),
            "final_estimate": seq[-1] if seq else None,
            "lock_fraction": lock_fraction(seq, reach.goal),
            "wrong_commit": wrong_commit(seq, reach.goal),
        })
    return out


def reach_metrics(scored: Sequence[dict[str, Any]]) -> dict[str, float | None]:
    """The three measures over :func:`score_reaches` rows: final accuracy, median lock fraction and the
    share of reaches with a wrong commit (None each when there is no reach)."""
    n = len(scored)
    return {
        "final_accuracy": sum(r["final_estimate"] == r["goal"] for r in scored) / n if n else None,
        "median_lock_fraction": statistics.median(r["lock_fraction"] for r in scored) if n else None,
        "wrong_commits": sum(r["wrong_commit"] for r in scored) / n if n else None,
    }
