"""Label the reaches of a recorded trace from the hand's motion: the ground truth a session needs.

A reach is a stretch of hand motion between two rests that ends at a goal: its goal is the one the hand
came to rest at (within ``near_m``). That is the usual ground truth of reach-intention studies when no
task log exists, and it is what ``hair bench quality --sessions`` scores against. Motions that end
nowhere near a goal (the hand withdrawn, the worker turning) are no reaches.

The hand speed is measured over a baseline (``baseline_s``) longer than one sample, so tracking jitter
of a few millimetres per sample does not read as motion; tracking losses split motions.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hair.errors import InvalidInputError
from hair.formats.trace import LabelledReach
from hair.types import Goal, Observation, check_number

__all__ = ["label_reaches"]


def _speeds(t: np.ndarray, p: np.ndarray, baseline_s: float) -> np.ndarray:
    """Hand speed at each sample: distance to the last sample at least ``baseline_s`` earlier (across a
    tracking gap, the one before it) over the time between them [m/s]; 0 at the first sample."""
    earlier = np.maximum(np.searchsorted(t, t - baseline_s + 1e-9, side="right") - 1, 0)
    dt = t - t[earlier]
    dist = np.linalg.norm(p - p[earlier], axis=1)
    return np.where(dt > 0, dist / np.where(dt > 0, dt, 1.0), 0.0)


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, end) index ranges where ``mask`` is True."""
    edges = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    return list(zip(np.flatnonzero(edges == 1).tolist(), np.flatnonzero(edges == -1).tolist()))


def label_reaches(observations: Sequence[Observation], goals: Sequence[Goal], near_m: float = 0.05,
                  speed_on: float = 0.15, baseline_s: float = 0.1, min_travel_m: float = 0.05,
                  max_gap_s: float = 1.0, stop_speed: float | None = None) -> list[LabelledReach]:
    """The reaches of a trace: hand motions that end at rest within ``near_m`` of a goal.

    Args:
        observations: The trace (samples without a hand are tracking losses); in a two-hand trace, both
            hands' reaches are labelled, in one time order.
        goals: The goal points.
        near_m: A motion that ends within this distance of a goal is a reach to it [m].
        speed_on: The hand moves while its speed exceeds this [m/s]; a reach spans the motion from where
            its speed first exceeds a third of it to where it falls below that again.
        baseline_s: Speeds are measured over this time [s].
        min_travel_m: Shorter motions (from start to end) are no reaches [m].
        max_gap_s: A tracking loss longer than this ends a motion [s].
        stop_speed: The motion ends where the speed falls below this [m/s] (default a third of
            ``speed_on``). Real hands rarely come to a full stop between sub-movements (a hand that
            grasps a block and carries it on slows to 5-10 cm/s), so recordings of people need a higher
            one than the simulator's minimum-jerk reaches: the importers use 0.1.

    Returns:
        The reaches in time order, each with its start and end time and its goal.
    """
    check_number(near_m, "near_m", 0.0, low_open=True)
    check_number(speed_on, "speed_on", 0.0, low_open=True)
    check_number(baseline_s, "baseline_s", 0.0, low_open=True)
    check_number(min_travel_m, "min_travel_m", 0.0)
    check_number(max_gap_s, "max_gap_s", 0.0, low_open=True)
    stop = speed_on / 3.0 if stop_speed is None else check_number(stop_speed, "stop_speed", 0.0, low_open=True)
    if stop > speed_on:
        raise InvalidInputError(f"stop_speed must not exceed speed_on ({speed_on}), got {stop}")
    ids = [g.id for g in goals]
    if len(set(ids)) != len(ids):
        raise InvalidInputError(f"goals must have distinct ids, got {ids}")
    if not goals:
        return []
    points = np.array([g.position for g in goals], dtype=float)
    reaches: set[LabelledReach] = set()
    for hand in ("hand", "left_hand"):  # the left hand's reaches too, in a two-hand trace
        seen = [(o.t, getattr(o, hand)) for o in observations if getattr(o, hand) is not None]
        if seen:
            reaches.update(_hand_reaches(np.array([s[0] for s in seen]), np.array([s[1] for s in seen], dtype=float),
                                         points, ids, near_m, speed_on, baseline_s, min_travel_m, max_gap_s,
                                                       stop))
    return sorted(reaches)


def _hand_reaches(t: np.ndarray, p: np.ndarray, points: np.ndarray, ids: list[str], near_m: float, speed_on: float,
                  baseline_s: float, min_travel_m: float, max_gap_s: float, stop: float) -> list[LabelledReach]:
    """label_reaches for one hand's samples (times ``t``, points ``p``)."""
    out: list[LabelledReach] = []
    # Stretches of tracking without a gap longer than max_gap_s, each on its own.
    cuts = np.flatnonzero(np.diff(t) > max_gap_s) + 1
    for lo, hi in zip(np.concatenate([[0], cuts]), np.concatenate([cuts, [t.size]])):
        ts, ps = t[lo:hi], p[lo:hi]
        speed = _speeds(ts, ps, baseline_s)
        moving = speed > stop  # still moving, if slowly
        for a, b in _runs(speed > speed_on):
            # Widen to where the hand is slow again. The speed looks back over the baseline, so it rises
            # late at the onset (shift the start back by half the baseline) and falls as the hand stops.
            while a > 0 and moving[a - 1]:
                a -= 1
            while b < ts.size and moving[b]:
                b += 1
            start = max(0, int(np.searchsorted(ts, ts[a] - baseline_s / 2)))
            end = max(start, b - 1)
            if np.linalg.norm(ps[end] - ps[start]) < min_travel_m:
                continue
            d = np.linalg.norm(points - ps[end], axis=1)
            k = int(d.argmin())
            reach = LabelledReach(round(float(ts[start]), 6), round(float(ts[end]), 6), ids[k])
            if d[k] <= near_m and reach.t_end > reach.t_start and (not out or out[-1] != reach):
                out.append(reach)
    return out
