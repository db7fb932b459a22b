"""A whole trace through the estimator at once (:meth:`GoalEstimator.run`): the compiled recursion for a
long trace, ``update`` sample by sample for a short one.

The recursion has two forms: ``GoalEstimator.update``, the readable reference, and its compiled kernel
(:mod:`hair.estimation.batch_kernel`), tested equal to it (probabilities to 1e-9, the same states,
validation and φ; tests/test_whole_trace.py). A trace of :data:`COMPILED_MIN` samples or more from a fresh
estimator goes through the kernel, 3-10x faster than ``update`` once loaded; a shorter one does not,
because loading the kernel (numba, some 0.5 s in a new process) would cost more than it saves. The estimator's own state
(its belief, its windows, the Viterbi path) lives in Python, so after a compiled run it is rebuilt from the
trace through ``update`` the first time it is needed again (``update``, ``run``, ``estimate``, ``path``, a
goal change): a run that is the estimator's whole life, as in ``hair estimate`` or a benchmark, never pays
for it, and one that goes on pays what ``update`` would have cost.

A mixin of :class:`~hair.estimation.GoalEstimator`: it uses the estimator's goals, parameters and state.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hair.errors import InvalidInputError
from hair.types import Estimate, Observation

__all__ = ["COMPILED_MIN", "WholeTrace"]

COMPILED_MIN = 20_000
"""Traces at least this long go through the compiled kernel (``run(..., compiled=None)``). Loading it costs
some 0.5 s in a new process, what ``update`` takes for 10,000-25,000 samples (docs/benchmarks.md); from
here on the kernel gains even in a new process."""


def _readonly(a: np.ndarray) -> np.ndarray:
    """``a`` made read-only: an Estimate's arrays are shared, never to be changed in place."""
    a.setflags(write=False)
    return a


class WholeTrace:
    """:meth:`run` for :class:`~hair.estimation.GoalEstimator`, and the state a compiled run defers."""

    _pending: list[Observation] | None = None

    def run(self, observations: Sequence[Observation], compiled: bool | None = None) -> list[Estimate]:
        """Fold in a whole trace; equal to ``[self.update(o) for o in observations]``.

        ``compiled``: True runs the compiled kernel (an error if this estimator cannot: it has observed
        samples already, or has no goals), False ``update`` sample by sample, None
        (the default) the kernel for a trace of :data:`COMPILED_MIN` samples or more where it can."""
        obs = list(observations)
        for o in obs:
            if not isinstance(o, Observation):
                raise InvalidInputError(f"run expects Observations, got {o!r}")
        self._catch_up()
        why = self._not_compilable()
        if compiled and why:
            raise InvalidInputError(f"run(compiled=True): this estimator {why}")
        if why or compiled is False or (compiled is None and len(obs) < COMPILED_MIN) or not obs:
            return [self.update(o) for o in obs]
        return self._run_compiled(obs)

    def _not_compilable(self) -> str:
        """Why the compiled kernel cannot run this estimator from here ('' if it can)."""
        if self._t_obs is not None:
            return "has observed samples already (the kernel starts from a fresh estimator; call reset())"
        if not self._points:
            return "has no goals"
        return ""

    def _run_compiled(self, obs: list[Observation]) -> list[Estimate]:
        """The kernel over ``obs``; the estimator's state is rebuilt from them when next needed."""
        from hair.estimation.batch_kernel import parameters, run_trace
        from hair.estimation.samples import trace_arrays

        t, hand, head, gaze = trace_arrays([obs])[0]
        probs, states, updated, v, phi = run_trace(t, hand, head, gaze, self._positions,
                                                   *parameters(self.params, len(self._points)))
        probs, v = _readonly(probs), _readonly(v)
        ids, names = self._ids, [self._labels[k] for k in states.tolist()]
        out = [Estimate(o.t, probs[k], ids, names[k], u, v[k], f)
               for k, (o, u, f) in enumerate(zip(obs, updated.tolist(), phi.tolist()))]
        self._pending = obs
        return out

    def _catch_up(self) -> None:
        """Rebuild the state a compiled run deferred, through ``update`` over its trace."""
        pending, self._pending = self._pending, None
        if pending is not None:
            for o in pending:
                self.update(o)
