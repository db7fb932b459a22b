"""Live HMD data: trace rows in as they arrive, one estimate row out per sample at once.

The bridge from a real HMD (or any process that streams the trace format of :mod:`hair.trace`, e.g.
over TCP into ``hair estimate -``) to the estimator: rows are parsed, estimated and written one by one,
flushed, so a consumer sees each sample's estimate before the next sample arrives. Rows with the hand
joints also get the hand action.
"""

from __future__ import annotations

import csv
import itertools
from collections.abc import Callable, Iterable
from typing import TextIO

from hair.errors import TraceFormatError
from hair.estimation import GoalEstimator, TwoHandEstimator
from hair.estimation.reader import HmdReader
from hair.trace import (
    KEYPOINT_COLUMNS,
    LEFT_HAND_COLUMNS,
    LEFT_KEYPOINT_COLUMNS,
    estimate_header,
    estimate_row,
    iter_trace,
)
from hair.types import Action, Estimate, Observation

__all__ = ["stream_estimates"]


def stream_estimates(lines: Iterable[str], estimator: GoalEstimator | TwoHandEstimator, out: TextIO, source: str = "<stream>",
                     estimates: list[Estimate] | None = None, actions: list[Action] | None = None,
                     left_actions: list[Action] | None = None,
                     on_bad_row: Callable[[TraceFormatError], None] | None = None,
                     on_sample: Callable[[Observation, Estimate, Action | None, Action | None], None] | None = None,
                     ) -> None:
    """Estimate every trace row of ``lines`` as it comes and write its estimate row to ``out`` at once.

    The header decides the columns and the :class:`~hair.estimation.reader.HmdReader`: with the
    left-hand columns, a GoalEstimator becomes a :class:`TwoHandEstimator` like it and each row names its
    hand (a column ``hand``); with the keypoint
    columns, each row also gets its hand action (a column ``action``), and with the left hand's keypoint
    columns the left hand's (a last column ``left_action``). ``estimates``, ``actions`` and
    ``left_actions``, if given, collect what was produced, and keep it when a malformed row stops the
    stream (the error names ``source`` and the line). With ``on_bad_row``, a malformed row is handed to
    it and skipped instead, and the stream goes on. ``on_sample``, if given, gets every sample with its
    estimate and hand actions as it is estimated (e.g. :class:`hair.record.LiveTraceRecorder`)."""
    estimates = [] if estimates is None else estimates
    actions = [] if actions is None else actions
    left_actions = [] if left_actions is None else left_actions
    rows = iter(lines)
    head: list[str] = []  # the lines up to the header, given back to the parser (line numbers stay right)
    for line in rows:
        head.append(line)
        if line.strip() and not line.lstrip().startswith("#"):
            break
    header = [c.strip() for c in head[-1].split(",")] if head else []
    reader = HmdReader(estimator, LEFT_HAND_COLUMNS[0] in header,
                       [h for h, cols in (("right", KEYPOINT_COLUMNS), ("left", LEFT_KEYPOINT_COLUMNS)) if cols[0] in header])
    writer = csv.writer(out)
    writer.writerow(estimate_header(reader.labels, "right" in reader.classifiers,
                                    isinstance(reader.estimator, TwoHandEstimator), "left" in reader.classifiers))
    out.flush()
    for obs in iter_trace(itertools.chain(head, rows), source, on_bad_row):
        reading = reader.update(obs)
        estimates.append(reading.estimate)
        action, left = reading.actions.get("right"), reading.actions.get("left")
        if action is not None:
            actions.append(action)
        if left is not None:
            left_actions.append(left)
        if on_sample is not None:
            on_sample(obs, estimates[-1], action, left)
        writer.writerow(estimate_row(estimates[-1], action, left))
        out.flush()
