"""Timelines of estimates and the measures of docs/design.md ("Measuring an estimator")."""

from __future__ import annotations

import statistics
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from hair.types import IRRATIONAL, UNKNOWN, Estimate

__all__ = [
    "ONSET_SPEED",
    "ONSET_ZONE_M",
    "Segment",
    "estimate_segments",
    "lock_fraction",
    "onset_index",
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


ONSET_ZONE_M = 0.08
"""The departure goal's zone [m] of :func:`onset_index`: the labels' ``near_m`` (a labelled reach arrives
within 8 cm of its goal; real hands rest a median 4.6 cm off the goal point, docs/human_model.json)."""
ONSET_SPEED = 0.15
"""A hand faster than this moves [m/s] (:func:`onset_index`): the labels' ``speed_on``, above the 5 cm/s of
a rest and the 5-10 cm/s at which a real hand carrying a block on drifts, below the 0.3-0.5 m/s of a
reach's first tenth."""
_ONSET_BASELINE_S = 0.1


def onset_index(times: Sequence[float], hands: Sequence, goals: np.ndarray, start: int, end: int,
                zone_m: float = ONSET_ZONE_M, speed_m_s: float = ONSET_SPEED) -> int:
    """Where a reach fairly begins: the first sample of ``start:end`` at which the hand (``hands``: per
    sample a point or None) is out of the departure goal's zone (the goal nearest where it set off, if
    within ``zone_m``), or, for a reach that sets off away from every goal (``goals``: (g, 3)), moves
    faster than ``speed_m_s``. A labelled reach starts where the speed first rises, a few samples before
    the hand has gone anywhere: naming the goal the hand still rests on there is no wrong commit."""
    seen = [k for k in range(start, end) if hands[k] is not None]
    if not seen:
        return start
    points = np.array([hands[k] for k in seen], float)
    goals = np.asarray(goals, float).reshape(-1, 3)
    d0 = np.linalg.norm(goals - points[0], axis=1) if len(goals) else np.array([np.inf])
    if d0.min() < zone_m:
        out = np.linalg.norm(points - goals[int(d0.argmin())], axis=1) >= zone_m
    else:
        t = np.array([times[k] for k in seen])
        earlier = np.maximum(np.searchsorted(t, t - _ONSET_BASELINE_S + 1e-9, side="right") - 1, 0)
        dt = t - t[earlier]
        speed = np.where(dt > 0, np.linalg.norm(points - points[earlier], axis=1) / np.where(dt > 0, dt, 1.0), 0.0)
        out = speed > speed_m_s
    hit = np.flatnonzero(out)
    return seen[int(hit[0])] if hit.size else seen[-1]


def score_reaches(times: list[float], states: list[str], reaches, hands: Sequence | None = None,
                  goals: np.ndarray | None = None) -> list[dict[str, Any]]:
    """Per reach with a true goal: the final estimate, the lock fraction and whether it wrongly
    committed, over the samples of the hand's motion (docs/design.md, "Measuring an estimator").

    ``reaches``: anything with ``goal`` (None: not scored), ``t_start`` and ``t_end`` [s], e.g. the
    scripted reaches of a run or the :class:`hair.formats.trace.LabelledReach` es of a reaches file. With the
    per-sample ``hands`` (points or None) and the goal points ``goals``, each reach is scored from its
    onset (:func:`onset_index`, reported as ``t_onset``), and the measures from the labelled start are
    kept as ``*_labelled``."""
    out = []
    t = np.asarray(times)
    fair = hands is not None and goals is not None
    for reach in reaches:
        if reach.goal is None:
            continue
        idx = np.flatnonzero((t >= reach.t_start - 1e-9) & (t <= reach.t_end + 1e-9))
        labelled = [states[i] for i in idx]
        seq, t_onset = labelled, reach.t_start
        if fair and idx.size:
            a = onset_index(times, hands, goals, int(idx[0]), int(idx[-1]) + 1)
            seq, t_onset = [states[i] for i in range(a, int(idx[-1]) + 1)], float(t[a])
        row = {
            "goal": reach.goal,
            "t_start": round(reach.t_start, 6),
            "t_end": round(reach.t_end, 6),
            "final_estimate": seq[-1] if seq else None,
            "lock_fraction": lock_fraction(seq, reach.goal),
            "wrong_commit": wrong_commit(seq, reach.goal),
        }
        if fair:
            row.update(t_onset=round(t_onset, 6), lock_fraction_labelled=lock_fraction(labelled, reach.goal),
                       wrong_commit_labelled=wrong_commit(labelled, reach.goal))
        out.append(row)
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
