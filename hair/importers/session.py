"""A :class:`~hair.importers.motion.Motion` written as a session folder: trace, goals and reaches.

Where the recording names no goals, the goals are where the hands come to rest, clustered: a rest is a
stretch of at least ``rest_s`` during which the hand moves slower than ``rest_speed``; its point is the
median over that stretch. The rests are clustered with scikit-learn's DBSCAN (``eps`` the largest gap
between neighbouring rests of one goal, ``min_visits`` rests to make a goal): it needs no goal count,
leaves one-off rests (a hand dropped anywhere) as noise rather than forcing them into a goal, and the
radius is a physical length one can reason about (objects on a table lie 10 cm or more apart). Rests
closer than ``min_reach_m`` horizontally to the head are the hands at the body, not on the table, and
make no goal. The reaches are then labelled by :func:`hair.bench.labels.label_reaches`.

The folder is written under a temporary name and renamed when complete, so an error leaves nothing
half-written.
"""

from __future__ import annotations

import shutil
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hair.bench.labels import label_reaches
from hair.errors import InvalidInputError
from hair.formats.trace import LabelledReach, read_goals, write_goals, write_reaches, write_trace
from hair.importers.motion import Motion, resample
from hair.types import Goal, check_number

__all__ = ["SessionOptions", "find_goals", "import_sessions", "rests"]


@dataclass(frozen=True)
class SessionOptions:
    """How a recording becomes a session (defaults: docs/real_motion.md).

    Attributes:
        rate: Resample to this HMD rate [Hz] (None: the recording's own).
        goals: A goals file to use instead of finding the goals.
        rest_speed, rest_s: A rest: slower than this [m/s] for at least this long [s].
        eps: DBSCAN's radius [m].
        min_visits: Rests that make a goal.
        min_reach_m: Rests nearer the head than this horizontally are no goal [m].
        near_m: A motion that ends within this of a goal is a reach to it [m] (label_reaches).
        speed_on: The hand moves while faster than this [m/s] (label_reaches).
        stop_speed: A reach ends where the hand is slower than this [m/s] (label_reaches).
    """

    rate: float | None = None
    goals: str | None = None
    rest_speed: float = 0.05
    rest_s: float = 0.3
    eps: float = 0.05
    min_visits: int = 2
    min_reach_m: float = 0.0
    near_m: float = 0.08
    speed_on: float = 0.15
    stop_speed: float = 0.1

    def __post_init__(self) -> None:
        for name in ("rest_speed", "rest_s", "eps", "near_m", "speed_on", "stop_speed"):
            check_number(getattr(self, name), name, 0.0, low_open=True)
        check_number(self.min_reach_m, "min_reach_m", 0.0)
        if self.rate is not None:
            check_number(self.rate, "rate", 0.0, low_open=True)
        if isinstance(self.min_visits, bool) or not isinstance(self.min_visits, int) or self.min_visits < 1:
            raise InvalidInputError(f"min_visits must be an integer >= 1, got {self.min_visits!r}")


def rests(motion: Motion, speed: float = 0.05, min_s: float = 0.3) -> list[tuple[str, float, np.ndarray]]:
    """The hands' rests: (hand, start time, median point) of each stretch of at least ``min_s`` seconds
    where the hand moves slower than ``speed`` (measured over 0.1 s); tracking losses end a rest."""
    out = []
    t = motion.t
    for hand, p in motion.hands.items():
        earlier = np.maximum(np.searchsorted(t, t - 0.1 + 1e-9, side="right") - 1, 0)
        dt = np.where(t > t[earlier], t - t[earlier], np.inf)
        v = np.linalg.norm(p - p[earlier], axis=1) / dt
        slow = np.isfinite(p).all(axis=1) & (v < speed)  # NaN speed (a loss) is not slow
        edges = np.diff(np.concatenate([[0], slow.astype(int), [0]]))
        for a, b in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)):
            if t[b - 1] - t[a] >= min_s:
                out.append((hand, float(t[a]), np.median(p[a:b], axis=0)))
    return sorted(out, key=lambda r: r[1])


def _table_rests(motion: Motion, options: SessionOptions) -> list[np.ndarray]:
    """The rest points of one motion that may be goals: out from the head by ``min_reach_m``."""
    points = []
    for _, t, p in rests(motion, options.rest_speed, options.rest_s):
        if motion.head is not None and options.min_reach_m > 0:
            head = motion.head[min(int(np.searchsorted(motion.t, t)), motion.t.size - 1)]
            if np.isfinite(head).all() and np.linalg.norm((p - head)[:2]) < options.min_reach_m:
                continue
        points.append(p)
    return points


def find_goals(motions: Sequence[Motion], options: SessionOptions = SessionOptions()) -> list[Goal]:
    """Goals where the hands come to rest in any of ``motions`` (recordings of one cell, in one frame;
    see the module's docstring), named ``goal_1``... from left to right as seen along the mean forward
    axis (or along x without a head)."""
    from sklearn.cluster import DBSCAN

    found = [p for motion in motions for p in _table_rests(motion, options)]
    if len(found) < options.min_visits:
        return []
    points = np.array(found)
    labels = DBSCAN(eps=options.eps, min_samples=options.min_visits).fit(points).labels_
    centres = [points[labels == k].mean(axis=0) for k in sorted(set(labels.tolist()) - {-1})]
    if not centres:
        return []
    side = np.array([1.0, 0.0, 0.0])
    forward = [m.forward for m in motions if m.forward is not None and np.isfinite(m.forward).any()]
    if forward:
        f = np.nanmean(np.concatenate(forward), axis=0)
        side = np.array([f[1], -f[0], 0.0])  # to the right of the forward axis
    order = np.argsort([c @ side for c in centres], kind="stable")
    return [Goal(f"goal_{i + 1}", centres[k]) for i, k in enumerate(order)]


def _write_session(out: Path, motion: Motion, goals: Sequence[Goal], options: SessionOptions) -> list[LabelledReach]:
    """One session folder, written under a temporary name and renamed once complete."""
    observations = motion.observations()
    reaches = label_reaches(observations, goals, near_m=options.near_m, speed_on=options.speed_on,
                             stop_speed=options.stop_speed)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    try:
        write_trace(tmp / "trace.csv", observations)
        write_goals(tmp / "goals.json", goals)
        write_reaches(tmp / "reaches.csv", reaches)
        tmp.rename(out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return reaches


def import_sessions(motions: Sequence[tuple[str, Motion]], out: str | Path, options: SessionOptions = SessionOptions()
                    ) -> tuple[list[Goal], dict[str, list[LabelledReach]]]:
    """Write each ``(name, motion)`` as the session folder ``out/name`` (trace.csv, goals.json,
    reaches.csv), all with the same goals (found over all of them: recordings of one cell); returns the
    goals and each session's reaches. No session folder may exist yet; each appears only once complete.

    Raises:
        InvalidInputError: A session folder exists, two names repeat, or no goal was found (give
            ``options.goals``).
    """
    out = Path(out)
    names = [name for name, _ in motions]
    if len(set(names)) != len(names):
        raise InvalidInputError(f"session names must be distinct, got {names}")
    taken = [str(out / n) for n in names if (out / n).exists()]
    if taken:
        raise InvalidInputError(f"output {taken[0]} exists; choose another -o or remove it")
    if out.exists() and not out.is_dir():
        raise InvalidInputError(f"output {out} is a file, not a folder")
    sampled = [(name, resample(m, options.rate)) for name, m in motions]
    goals = read_goals(options.goals) if options.goals else find_goals([m for _, m in sampled], options)
    if not goals:
        raise InvalidInputError(f"{names}: no goal found (no place where a hand rested {options.min_visits} times "
                                f"or more, {options.eps:g} m apart at most); give a goals file")
    out.mkdir(parents=True, exist_ok=True)
    return goals, {name: _write_session(out / name, m, goals, options) for name, m in sampled}
