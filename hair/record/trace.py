"""Recordings of HMD traces without the simulator: a replayed trace (``hair estimate --record``) and a
live stream as it arrives, on the run recordings' entity tree (:mod:`hair.record.entities`)."""

from __future__ import annotations

import uuid
from pathlib import Path

import numpy as np
import rerun as rr

from hair.errors import InvalidInputError
from hair.record import entities as E
from hair.record.blueprint import blueprint
from hair.record.columns import (
    _IRRATIONAL_RGB,
    _PALETTE,
    _UNKNOWN_RGB,
    _hand_columns,
    _strips,
)
from hair.record.entities import TIMELINE
from hair.types import HANDS, UNKNOWN


def record_trace(path: str | Path, goals, observations, estimates, actions=None, reaches=None,
                 title: str = "") -> Path:
    """A recording of a replayed HMD trace (``hair estimate --record``): what the HMD saw and what the
    estimator made of it, on the run recordings' timeline (the trace's clock) and entity names, so the
    viewer and ``hair plot`` read it alike.

    Entities: ``world/goals/<goal>`` (points), ``world/human/head`` and ``world/human/gaze`` (the HMD
    position and forward axis), ``world/human/hand_right/point`` and ``.../hand_left/point`` (the hand
    points), ``world/human/hand_right/keypoints`` and ``/bones`` (with the 21 joints; ``hand_left``
    alike), ``estimate/probability/<state>``, ``estimate/state``, ``estimate/hand`` (two-hand
    estimates), ``estimate/action``, ``estimate/left_action`` and ``estimate/tracking``, and
    ``truth/<goal>`` from labelled ``reaches`` (1 during a reach to that goal). ``actions``: by hand
    (``right``, ``left``), one per observation each.
    """
    actions = {side: acts for side, acts in (actions or {}).items() if acts}
    counts = {"estimates": estimates, **{f"{side} actions": acts for side, acts in actions.items()}}
    if any(v is not None and len(v) != len(observations) for v in counts.values()):
        raise InvalidInputError(f"record_trace needs one estimate (and action) per observation, got "
                                f"{len(observations)} observations, "
                                + ", ".join(f"{len(v)} {k}" for k, v in counts.items() if v is not None))
    labels = estimates[0].labels if estimates else (*(g.id for g in goals), UNKNOWN, "irrational")
    rec, colours = _trace_stream(path, goals, labels, title)
    if observations:
        _trace_columns(rec, labels, observations, estimates, actions, {})
        if reaches:
            t = rr.TimeColumn(TIMELINE, duration=np.array([o.t for o in observations]))
            times = np.array([o.t for o in observations])
            for goal in colours:
                inside = np.zeros(times.size)
                for r in reaches:
                    if r.goal == goal:
                        inside[(times >= r.t_start) & (times <= r.t_end)] = 1.0
                rec.send_columns(E.under(E.TRUTH, goal), indexes=[t], columns=rr.Scalars.columns(scalars=inside))
    rec.flush(timeout_sec=1e38)
    rec.disconnect()
    return Path(path)


class LiveTraceRecorder:
    """:func:`record_trace` as a live stream arrives: the samples go to the file every ``batch`` samples
    (and on :meth:`close`), so a stream that is killed keeps its recording up to the last batch
    (``hair estimate - --record``). Same entities and blueprint as :func:`record_trace`."""

    def __init__(self, path: str | Path, goals, labels, title: str = "live stream", batch: int = 30) -> None:
        self.path = Path(path)
        self._labels = tuple(labels)
        self._rec, _ = _trace_stream(self.path, goals, self._labels, title)
        self._batch = max(int(batch), 1)
        self._pending: list[tuple] = []
        self._last_text: dict[str, str | None] = {}
        self.samples = 0

    def add(self, observation, estimate, actions=None) -> None:
        """One sample: what the HMD saw, the estimate and the hand actions by hand (those with a classifier)."""
        self._pending.append((observation, estimate, actions or {}))
        self.samples += 1
        if len(self._pending) >= self._batch:
            self._send()

    def _send(self) -> None:
        if not self._pending:
            return
        obs, est, acts = (list(x) for x in zip(*self._pending))
        self._pending = []
        _trace_columns(self._rec, self._labels, obs, est, {side: [a[side] for a in acts] for side in acts[0]},
                       self._last_text)
        self._rec.flush(timeout_sec=10.0)

    def close(self) -> Path:
        self._send()
        self._rec.flush(timeout_sec=1e38)
        self._rec.disconnect()
        return self.path


def _trace_stream(path: str | Path, goals, labels, title: str):
    """A recording stream to ``path`` with a trace recording's static part (goals, series styles, the
    blueprint); returns it and the goals' colours."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    rec = rr.RecordingStream("hair", recording_id=str(uuid.uuid4()))
    rec.set_sinks(rr.FileSink(str(path)))
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    colours = {g.id: _PALETTE[k % len(_PALETTE)] for k, g in enumerate(goals)}
    for g in goals:
        rec.log(E.goal(g.id), rr.Points3D([g.position], radii=[0.03], colors=[colours[g.id]], labels=[g.id]),
                static=True)
    for label in labels:
        colour = colours.get(label, _UNKNOWN_RGB if label == UNKNOWN else _IRRATIONAL_RGB)
        rec.log(E.under(E.PROBABILITY, label), rr.SeriesLines(colors=[colour], names=[label], widths=[2.0]), static=True)
        if label in colours:
            rec.log(E.under(E.TRUTH, label), rr.SeriesLines(colors=[colour], names=[f"truth: {label}"]), static=True)
    rec.log(E.hand_point("right"), rr.Points3D.from_fields(colors=[[255, 170, 60]], radii=[0.015]), static=True)
    rec.log(E.hand_point("left"), rr.Points3D.from_fields(colors=[[60, 170, 255]], radii=[0.015]), static=True)
    rec.send_blueprint(blueprint(title, simulated=False, two_hands=True))
    return rec, colours


def _trace_columns(rec, labels, observations, estimates, actions: dict, last_text: dict) -> None:
    """Send one stretch of a trace recording as columns (``last_text``: the last text per text entity,
    carried from stretch to stretch so that a text is logged only when it changes)."""
    t = rr.TimeColumn(TIMELINE, duration=np.array([o.t for o in observations]))

    def points(entity: str, values: list) -> None:  # one point per sample that has one, none else
        flat = np.array([v for v in values if v is not None], dtype=float).reshape(-1, 3)
        rec.send_columns(entity, indexes=[t], columns=rr.Points3D.columns(positions=flat).partition(
            [0 if v is None else 1 for v in values]))

    points(E.HEAD, [o.head for o in observations])
    for side in HANDS:
        if side == "right" or any(o.point(side) is not None for o in observations):
            points(E.hand_point(side), [o.point(side) for o in observations])
    rays = [None if o.head is None else np.stack([o.head, o.head + 1.5 * o.gaze]) for o in observations]
    strips = np.array([r for r in rays if r is not None], dtype=float).reshape(-1, 2, 3)
    rec.send_columns(E.GAZE, indexes=[t], columns=rr.LineStrips3D.columns(strips=_strips(strips)).partition(
        [0 if r is None else 1 for r in rays]))
    for side in HANDS:
        joints = [o.joints(side) for o in observations]
        if any(j is not None for j in joints):
            for entity, columns in _hand_columns(E.hand(side), joints):
                rec.send_columns(entity, indexes=[t], columns=columns)
    rec.send_columns(E.TRACKING, indexes=[t], columns=rr.Scalars.columns(
        scalars=np.array([o.hand is not None for o in observations], dtype=float)))
    if estimates:
        probs = np.array([e.probs for e in estimates])
        for k, label in enumerate(labels):
            rec.send_columns(E.under(E.PROBABILITY, label), indexes=[t], columns=rr.Scalars.columns(scalars=probs[:, k]))
    for entity, texts in ((E.STATE, [e.state for e in estimates]),
                          (E.HAND, [e.hand for e in estimates]),
                          *((E.action(side), [a.label for a in acts]) for side, acts in actions.items())):
        last = last_text.get(entity)
        for o, text in zip(observations, texts):
            if text is not None and text != last:
                rec.set_time(TIMELINE, duration=o.t)
                rec.log(entity, rr.TextDocument(text))
                last = text
        last_text[entity] = last
