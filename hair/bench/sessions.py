"""Recorded sessions as reaches of the quality benchmark: compare and tune estimators on your own data.

A session is a folder with the HMD trace (``trace.csv``, the format of :mod:`hair.formats.trace`), the goals
(``goals.json`` or ``goals.toml``) and the labelled reaches (``reaches.csv``, see :mod:`hair.formats.trace`):
one row per reach, from when the hand set off to when it arrived [s, the trace's clock], and the goal
it went for. ``hair run`` writes all three into its run folder, so every run is a session; for real HMD
data, label the reaches by hand or from the task log. The estimators run over the whole trace, as they
would live, and each reach is scored on its own samples, as ``hair run`` scores its reaches.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np

from hair.bench.reaches import Reach
from hair.errors import InvalidInputError, TraceFormatError
from hair.formats.trace import read_goals, read_reaches, read_trace

__all__ = ["SessionCondition", "load_session", "load_sessions", "session_folders", "starts_away", "trials"]


class SessionCondition(NamedTuple):
    """The condition of a recorded reach: which session it is from, whether the HMD saw the gaze, and its
    source (the folder that holds the session: one import, one cell)."""

    session: str
    gaze: bool
    source: str = ""

    def groups(self) -> dict[str, str]:
        """The groups a report breaks results down by (as :meth:`hair.bench.reaches.Condition.groups`)."""
        return {"source": self.source, "session": self.session, "gaze": "gaze" if self.gaze else "no gaze"}


def _goals_file(folder: Path) -> Path:
    for name in ("goals.json", "goals.toml"):
        if (folder / name).exists():
            return folder / name
    raise TraceFormatError(f"session {folder} has no goals.json or goals.toml")


def load_session(folder: str | Path) -> list[Reach]:
    """The labelled reaches of one session folder as :class:`~hair.bench.reaches.Reach` es.

    The reaches share the whole trace and are each scored on their samples from ``t_start`` to ``t_end``:
    an estimator runs over the session once, as it would live, and sees what came before each reach.

    Raises:
        TraceFormatError: A file is missing or malformed, or a reach names a goal the goals file lacks
            or lies outside the trace.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise TraceFormatError(f"session {folder} is not a folder (it needs trace.csv, goals.json and reaches.csv)")
    trace = tuple(read_trace(folder / "trace.csv"))  # one for all its reaches: each estimator runs over it once
    goals = tuple(read_goals(_goals_file(folder)))
    labelled = read_reaches(folder / "reaches.csv")
    ids = [g.id for g in goals]
    times = np.array([o.t for o in trace])
    out = []
    for k, lab in enumerate(labelled, 1):
        where = f"session {folder}, reach {k} ({lab.t_start:g}-{lab.t_end:g} s)"
        if lab.goal not in ids:
            raise TraceFormatError(f"{where}: unknown goal {lab.goal!r}; goals: {ids}")
        start = int(np.searchsorted(times, lab.t_start - 1e-9))
        end = int(np.searchsorted(times, lab.t_end + 1e-9, side="right"))
        if end - start < 1:
            span = f"{times[0]:g}-{times[-1]:g} s" if times.size else "empty"
            raise TraceFormatError(f"{where}: no trace sample in it (the trace spans {span})")
        gaze = any(o.gaze is not None for o in trace[start:end])
        out.append(Reach(SessionCondition(folder.name, gaze, folder.parent.name), goals, lab.goal, trace, start, end))
    return out


def session_folders(folders: Sequence[str | Path]) -> list[Path]:
    """The session folders among ``folders``: each one that holds a trace.csv, and for one that does not,
    the session folders inside it at any depth (``hair import ... -o DIR`` writes them one level down,
    ``tools/bench_real.py`` two), in path order."""
    out = []
    for folder in map(Path, folders):
        inner = sorted(p.parent for p in folder.rglob("trace.csv")) if folder.is_dir() else []
        out += inner if inner and not (folder / "trace.csv").exists() else [folder]
    return out


def load_sessions(folders: Sequence[str | Path]) -> list[Reach]:
    """:func:`load_session` of each folder (a folder of sessions stands for those in it,
    :func:`session_folders`), in order; at least one reach in all."""
    if not folders:
        raise InvalidInputError("sessions: give at least one session folder")
    reaches = [r for folder in session_folders(folders) for r in load_session(folder)]
    if not reaches:
        raise InvalidInputError(f"sessions {[str(f) for f in folders]} hold no labelled reach")
    return reaches


def trials(reaches: Sequence[Reach], lead_s: float = 0.3) -> list[Reach]:
    """Each reach cut out of its session as its own trace, from ``lead_s`` before it sets off to where it
    arrives: the form of trial-based studies, where every reach is recorded on its own and an
    estimator starts afresh at each (the estimators then see nothing of what came before it)."""
    if not (isinstance(lead_s, (int, float)) and math.isfinite(lead_s) and lead_s >= 0):
        raise InvalidInputError(f"trials: lead_s must be a finite time >= 0 [s], got {lead_s!r}")
    out = []
    for reach in reaches:
        t = np.array([o.t for o in reach.observations])
        first = int(np.searchsorted(t, t[reach.start] - lead_s - 1e-9))
        end = len(reach.observations) if reach.end is None else reach.end
        out.append(reach._replace(observations=reach.observations[first:end], start=reach.start - first, end=None))
    return out


def starts_away(reaches: Sequence[Reach], min_m: float = 0.08) -> list[Reach]:
    """The reaches whose hand sets off at least ``min_m`` from every goal. A reach from one goal to the
    next starts with the hand on a goal, which every estimator that names a resting hand's goal names: a
    wrong commit at its first sample, whatever it makes of the motion. The suite's reaches (and those of
    trial-based studies, which start from a home position) set off away from the goals."""
    out = []
    for r in reaches:
        o = r.observations[r.start]
        hand = o.hand if o.hand is not None else o.left_hand
        if hand is not None and min(float(np.linalg.norm(np.asarray(g.position) - hand)) for g in r.goals) >= min_m:
            out.append(r)
    return out
