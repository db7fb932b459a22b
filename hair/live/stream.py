"""Live HMD data: trace rows in as they arrive, one estimate row out per sample at once.

The bridge from a real HMD (or any process that streams the trace format of :mod:`hair.formats.trace`, e.g.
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
from hair.formats.estimates import estimate_header, estimate_row
from hair.formats.trace import HAND_COLUMNS, JOINT_COLUMNS, iter_trace
from hair.types import HANDS, Action, Estimate, Observation

__all__ = ["stream_estimates"]


def stream_estimates(lines: Iterable[str], estimator: GoalEstimator | TwoHandEstimator, out: TextIO, source: str = "<stream>",
                     estimates: list[Estimate] | None = None, actions: dict[str, list[Action]] | None = None,
                     on_bad_row: Callable[[TraceFormatError], None] | None = None,
                     on_sample: Callable[[Observation, Estimate, dict[str, Action]], None] | None = None,
                     ) -> None:
    """Estimate every trace row of ``lines`` as it comes and write its estimate row to ``out`` at once.

    The header decides the columns and the :class:`~hair.estimation.reader.HmdReader`: with the
    left-hand columns, a GoalEstimator becomes a :class:`TwoHandEstimator` like it and each row names its
    hand (a column ``hand``); with the keypoint
    columns, each row also gets its hand action (a column ``action``), and with the left hand's keypoint
    columns the left hand's (a last column ``left_action``). ``estimates`` and ``actions`` (by hand,
    ``right`` and ``left``), if given, collect what was produced, and keep it when a malformed row stops the
    stream (the error names ``source`` and the line). With ``on_bad_row``, a malformed row is handed to
    it and skipped instead, and the stream goes on. ``on_sample``, if given, gets every sample with its
    estimate and hand actions as it is estimated (e.g. :class:`hair.record.LiveTraceRecorder`)."""
    estimates = [] if estimates is None else estimates
    actions = {} if actions is None else actions
    rows = iter(lines)
    head: list[str] = []  # the lines up to the header, given back to the parser (line numbers stay right)
    for line in rows:
        head.append(line)
        if line.strip() and not line.lstrip().startswith("#"):
            break
    header = [c.strip() for c in head[-1].split(",")] if head else []
    reader = HmdReader(estimator, HAND_COLUMNS["left"][0] in header, [h for h in HANDS if JOINT_COLUMNS[h][0] in header])
    for side in reader.classifiers:
        actions.setdefault(side, [])
    writer = csv.writer(out)
    writer.writerow(estimate_header(reader.labels, tuple(reader.classifiers), isinstance(reader.estimator, TwoHandEstimator)))
    out.flush()
    for obs in iter_trace(itertools.chain(head, rows), source, on_bad_row):
        reading = reader.update(obs)
        estimates.append(reading.estimate)
        for side, action in reading.actions.items():
            actions[side].append(action)
        if on_sample is not None:
            on_sample(obs, estimates[-1], reading.actions)
        writer.writerow(estimate_row(estimates[-1], reading.actions))
        out.flush()
