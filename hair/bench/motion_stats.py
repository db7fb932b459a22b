"""Statistics of human reaches: what the human model is measured by, on real people and on itself.

One function per statistic over :class:`~hair.bench.reaches.Reach` es (a reach's scored samples from
``start`` to ``end``), so the same code measures the imported recordings (``tools/measure_human.py``)
and checks that the model's own reaches reproduce them (the tests). Each reach's hand is its ``hand``
point, else its ``left_hand`` (a one-hand import of the left hand).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np

from hair.bench.reaches import Reach

__all__ = ["QUANTILES", "reach_stats", "summarise_stats"]

QUANTILES = (0.1, 0.25, 0.5, 0.75, 0.9)
"""The quantiles each statistic is summarised by."""

TURNED_DEG = 10.0
"""A head turned towards the goal during a reach when its angle to the goal fell by more than this."""


def _hand(reach: Reach) -> tuple[np.ndarray, np.ndarray]:
    """Times and hand points (NaN while lost) of a reach's scored samples."""
    obs = reach.observations[reach.start:reach.end]
    key = "hand" if any(o.hand is not None for o in obs) else "left_hand"
    t = np.array([o.t for o in obs])
    p = np.array([getattr(o, key) if getattr(o, key) is not None else (np.nan,) * 3 for o in obs], dtype=float)
    return t, p


def _head_angles(reach: Reach, goal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Times and angles [deg] between the HMD's forward axis and the direction to ``goal``, over the
    reach's samples and the second before it."""
    t_start = reach.observations[reach.start].t
    obs = [o for o in reach.observations[:reach.end] if o.t >= t_start - 1.0 and o.gaze is not None]
    if not obs:
        return np.empty(0), np.empty(0)
    to = goal[None] - np.array([o.head for o in obs])
    fwd = np.array([o.gaze for o in obs])
    cos = np.einsum("ij,ij->i", to, fwd) / (np.linalg.norm(to, axis=1) * np.linalg.norm(fwd, axis=1))
    return np.array([o.t for o in obs]), np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def _submovements(speed: np.ndarray, floor: float) -> int:
    """Speed peaks above ``floor`` whose trough to the next peak falls below 70% of the lower one."""
    peaks = [k for k in range(1, speed.size - 1) if speed[k] >= speed[k - 1] and speed[k] > speed[k + 1]
             and speed[k] > floor]
    count = 1 if peaks else 0
    for a, b in itertools.pairwise(peaks):
        if speed[a:b + 1].min() < 0.7 * min(speed[a], speed[b]):
            count += 1
    return count


def reach_stats(reach: Reach) -> dict[str, float]:
    """One reach's statistics (NaN where a reach has no data for one):

    - ``rest_offset_m``: the hand's distance from the goal point where it comes to rest;
    - ``rest_drop_m``: how far below (+) or above (-) the goal point it rests;
    - ``duration_s``, ``travel_m``: the reach's time and its start-to-end distance;
    - ``peak_ratio``: peak speed over mean speed (1.875 for a minimum-jerk reach);
    - ``submovements``: speed peaks separated by a dip (1: one smooth movement);
    - ``head_arrival_deg``: the head's forward axis off the goal as the hand arrives;
    - ``head_turn_deg``: how far that angle fell from its largest in the second before the reach on;
    - ``head_turned_deg``: the same for the reaches whose head turned (by more than :data:`TURNED_DEG`);
    - ``head_lead_s``: how long before the hand's arrival the head had made half of that turn (only for
      reaches whose head turned by more than :data:`TURNED_DEG`).
    """
    goal = np.array(next(g.position for g in reach.goals if g.id == reach.truth), dtype=float)
    t, p = _hand(reach)
    ok = ~np.isnan(p[:, 0])
    nan = math.nan
    out = dict.fromkeys(("rest_offset_m", "rest_drop_m", "duration_s", "travel_m", "peak_ratio", "submovements",
                         "head_arrival_deg", "head_turn_deg", "head_turned_deg", "head_lead_s"), nan)
    if ok.sum() >= 3:
        t, p = t[ok], p[ok]
        out["rest_offset_m"] = float(np.linalg.norm(p[-1] - goal))
        out["rest_drop_m"] = float(goal[2] - p[-1][2])
        out["duration_s"] = float(t[-1] - t[0])
        out["travel_m"] = float(np.linalg.norm(p[-1] - p[0]))
        speed = np.linalg.norm(np.diff(p, axis=0), axis=1) / np.maximum(np.diff(t), 1e-9)
        path = float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())
        if out["duration_s"] > 0 and path > 0:
            out["peak_ratio"] = float(speed.max() / (path / out["duration_s"]))
            out["submovements"] = float(_submovements(speed, 0.1))
    th, ang = _head_angles(reach, goal)
    if ang.size:
        t_end = reach.observations[(reach.end or len(reach.observations)) - 1].t
        arrival = float(ang[-1])
        top = int(ang.argmax())
        out["head_arrival_deg"] = arrival
        out["head_turn_deg"] = float(ang[top] - arrival)
        out["head_turned_deg"] = out["head_turn_deg"] if out["head_turn_deg"] > TURNED_DEG else nan
        if out["head_turn_deg"] > TURNED_DEG:
            half = arrival + out["head_turn_deg"] / 2
            k = top + int(np.argmax(ang[top:] <= half))
            out["head_lead_s"] = float(t_end - th[k])
    return out


def summarise_stats(reaches: Sequence[Reach]) -> dict[str, dict[str, float]]:
    """Per statistic: the number of reaches that have it, its quantiles (:data:`QUANTILES`), the share
    of reaches whose head turned (``head_turned_share``) and of those made of two or more movements
    (``submovement_share``)."""
    rows = [reach_stats(r) for r in reaches]
    out: dict[str, dict[str, float]] = {}
    for key in rows[0] if rows else ():
        values = np.array([r[key] for r in rows], dtype=float)
        values = values[~np.isnan(values)]
        entry: dict[str, float] = {"n": int(values.size)}
        if values.size:
            entry.update({f"q{int(q * 100)}": round(float(np.quantile(values, q)), 4) for q in QUANTILES})
            entry["mean"] = round(float(values.mean()), 4)
        out[key] = entry
    turns = np.array([r["head_turn_deg"] for r in rows], dtype=float)
    turns = turns[~np.isnan(turns)]
    if turns.size:
        out["head_turned_share"] = {"n": int(turns.size), "value": round(float((turns > TURNED_DEG).mean()), 4)}
    subs = np.array([r["submovements"] for r in rows], dtype=float)
    subs = subs[~np.isnan(subs)]
    if subs.size:
        out["submovement_share"] = {"n": int(subs.size), "value": round(float((subs >= 2).mean()), 4)}
    return out
