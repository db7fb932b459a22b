"""Many traces at once: the estimator's recursion compiled (numba), run over a batch of traces.

Tuning and the reach benchmark run one estimator over each of hundreds of short traces, and the ``hair``
preset's update is sequential Python (its hand filter, its update selection, its gaze gates depend on the
previous sample). :func:`run_batch` reads every trace's samples into arrays in one pass and runs the same
recursion over each in compiled code (:mod:`hair.estimation.batch_kernel`), so the per-sample Python is
paid once per sample read, not once per step of the recursion. It equals ``GoalEstimator(goals, preset,
**params).update`` sample by sample (probabilities to 1e-9, the same states; tests/test_batch.py) for every
preset, except after hand steps under a micrometre with ``min_step`` 0, where the paper's validation
divides by a span of that size and any two formulas part after the ninth digit (there they agree to 1e-7).
A trace without goals or samples runs through ``GoalEstimator`` itself. The first call compiles the kernel (some
seconds; numba caches it beside the module for later processes).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from hair.errors import InvalidInputError
from hair.estimation.batch_kernel import parameters, run_trace
from hair.estimation.estimator import GoalEstimator
from hair.estimation.presets import resolve_params
from hair.estimation.samples import trace_arrays
from hair.types import Goal, Observation

__all__ = ["BatchResult", "run_batch"]


class BatchResult(NamedTuple):
    """One trace's estimates: per sample the probabilities (n, g + 2; goals, unknown, irrational), the
    reported state's index into ``labels`` and whether the sample updated the belief."""

    labels: tuple[str, ...]
    probs: np.ndarray
    states: np.ndarray
    updated: np.ndarray

    @property
    def state_names(self) -> list[str]:
        return [self.labels[k] for k in self.states]


def run_batch(traces: Sequence[tuple[Sequence[Goal], Sequence[Observation]]], preset: str = "hair",
              **params) -> list[BatchResult]:
    """The estimates of each (goals, observations) trace, as a fresh ``GoalEstimator(goals, preset,
    **params)`` would make them sample by sample (``update``, not ``run``)."""
    p = resolve_params(preset, **params)
    out: list[BatchResult | None] = [None] * len(traces)
    compiled, alone = [], []
    for i, (goals, obs) in enumerate(traces):
        if not all(type(o) is Observation for o in obs):  # the exact type first: the common case, fast
            bad = next((o for o in obs if not isinstance(o, Observation)), None)
            if bad is not None:
                raise InvalidInputError(f"run_batch: trace {i} holds {bad!r}, not an Observation")
        (alone if not goals or not obs else compiled).append(i)
    for i in alone:
        out[i] = _one_by_one(traces[i], preset, params)
    for g in {len(traces[i][0]) for i in compiled}:
        p.transition.check(g)
    if compiled:
        samples = trace_arrays([traces[i][1] for i in compiled])
        by_count = {g: parameters(p, g) for g in {len(traces[i][0]) for i in compiled}}
        for i, arrays in zip(compiled, samples):
            goals = traces[i][0]
            probs, states, updated, _v, _phi = run_trace(*arrays, np.array([g.position for g in goals], float),
                                               *by_count[len(goals)])
            out[i] = BatchResult((*(g.id for g in goals), "unknown", "irrational"), probs, states, updated)
    return out  # type: ignore[return-value]


def _one_by_one(trace: tuple[Sequence[Goal], Sequence[Observation]], preset: str, params: dict) -> BatchResult:
    est = GoalEstimator(trace[0], preset, **params)
    es = [est.update(o) for o in trace[1]]
    labels = est.labels
    return BatchResult(labels, np.array([e.probs for e in es]).reshape(-1, len(labels)),
                       np.array([labels.index(e.state) for e in es], int), np.array([e.updated for e in es], bool))
