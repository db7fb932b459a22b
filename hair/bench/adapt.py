"""Online adaptation: an estimator that calibrates itself on the reaches it sees, while it runs.

:class:`AdaptiveEstimator` answers each sample as its current :class:`~hair.estimation.GoalEstimator`
does. While the hand rests (no faster than ``rest_speed`` for ``rest_s``) it labels the reaches completed
so far as ``hair import`` labels them (:func:`hair.bench.labels.label_reaches`: motions that end at rest
at a goal). Every ``every`` new reaches, from ``min_reaches`` on, it re-tunes
(:func:`hair.bench.calibrate.fit`, on the compiled batch kernel) on every other completed reach. It
takes the candidate only where the candidate beats the current parameters on the completed reaches held
out of that tuning, by ``margin`` in the score. A change happens only at rest, so between reaches. The new
estimator is warmed on the last ``warm_s`` of samples, and each change is kept in :attr:`changes`.

By default the labelling and the tuning run in the sample that finds the hand at rest, so a replay
(``hair estimate --adapt``) makes its changes at the same samples every time. With ``background`` (a
live session) they run in a worker thread, off the sample path, and a tuning's outcome is taken at the
first rest after it finished: the same changes, at the next rest or later.
"""

from __future__ import annotations

import dataclasses
import threading
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from hair.bench.calibrate import CalibrationSpec, fit, scored
from hair.bench.labels import label_reaches
from hair.bench.quality import Entry, summarise
from hair.bench.reaches import Reach
from hair.bench.sessions import SessionCondition
from hair.errors import InvalidInputError
from hair.estimation import GoalEstimator
from hair.estimation.presets import resolve_params
from hair.types import Estimate, Goal, Observation

__all__ = ["AdaptOptions", "AdaptiveEstimator", "ParamChange"]


@dataclasses.dataclass(frozen=True)
class AdaptOptions:
    """When and how the estimator re-tunes itself.

    Attributes:
        min_reaches: Completed reaches before the first tuning.
        every: New completed reaches between tunings.
        margin: A candidate must beat the current parameters by this much in the score, held out.
        rest_speed, rest_s: The hand rests while no faster than this [m/s] for this long [s].
        warm_s: A new estimator is run silently over this much of the last samples [s].
        spec: The search (parameters, trials, score, seed).
    """

    min_reaches: int = 20
    every: int = 10
    margin: float = 0.05
    rest_speed: float = 0.05
    rest_s: float = 0.3
    warm_s: float = 2.0
    spec: CalibrationSpec = dataclasses.field(default_factory=lambda: CalibrationSpec(trials=30))

    def __post_init__(self) -> None:
        for name in ("min_reaches", "every"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < (4 if name == "min_reaches" else 1):
                raise InvalidInputError(f"{name} must be an integer >= {4 if name == 'min_reaches' else 1}, got {value!r}")
        for name in ("margin", "rest_speed", "rest_s", "warm_s"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and np.isfinite(value) and value >= 0):
                raise InvalidInputError(f"{name} must be a finite number >= 0, got {value!r}")


class ParamChange(NamedTuple):
    """One change of the estimator's parameters: when [s], on how many completed reaches, the parameters
    now (the changes to the base preset), and the held-out scores that decided it."""

    t: float
    reaches: int
    params: dict[str, Any]
    score_before: float
    score_after: float


class AdaptiveEstimator:
    """A :class:`GoalEstimator` of ``preset`` that re-tunes itself between reaches (see the module)."""

    def __init__(self, goals: Sequence[Goal], preset: str = "hair", params: dict[str, Any] | None = None,
                 options: AdaptOptions | None = None, background: bool = False) -> None:
        self.goals, self.preset = list(goals), preset
        self.params: dict[str, Any] = dict(params or {})
        resolve_params(preset, **self.params)  # a bad preset or parameter: refused now
        self.options = options or AdaptOptions(spec=CalibrationSpec(base=preset, trials=30))
        self.estimator = GoalEstimator(self.goals, preset, **self.params)
        self.observations: list[Observation] = []
        self.changes: list[ParamChange] = []
        self.versions: list[int] = []  # per sample: the changes in force when it was estimated
        self._tuned_at = 0  # completed reaches at the last tuning
        self._rest_since: float | None = None
        self._checked_rest = False  # this rest already looked at
        self.background = background  # tune in a worker thread, its outcome taken at the next rest
        self._worker: threading.Thread | None = None
        self._outcome: tuple | None = None

    @property
    def labels(self) -> tuple[str, ...]:
        return self.estimator.labels

    @property
    def goal_ids(self) -> tuple[str, ...]:
        return self.estimator.goal_ids

    @property
    def version(self) -> int:
        """How many changes of parameters are in force (0: the preset's own)."""
        return len(self.changes)

    def run(self, observations: Sequence[Observation]) -> list[Estimate]:
        """:meth:`update` over a trace (as a live session would see it, sample by sample)."""
        return [self.update(o) for o in observations]

    def update(self, obs: Observation) -> Estimate:
        """The current estimator's estimate of ``obs``; at the start of a rest, the adaptation's turn."""
        self.observations.append(obs)
        estimate = self.estimator.update(obs)
        self.versions.append(len(self.changes))
        if self._at_rest(obs) and not self._checked_rest:
            self._checked_rest = True
            self._adapt(obs.t)
        return estimate

    def _at_rest(self, obs: Observation) -> bool:
        """Whether the hand has been still for ``rest_s`` (a lost hand is no rest)."""
        o = self.options
        if obs.hand is None or len(self.observations) < 2 or self.observations[-2].hand is None:
            self._rest_since, self._checked_rest = None, False
            return False
        prev = self.observations[-2]
        dt = max(obs.t - prev.t, 1e-9)
        if float(np.linalg.norm(np.asarray(obs.hand) - np.asarray(prev.hand))) / dt > o.rest_speed:
            self._rest_since, self._checked_rest = None, False
            return False
        if self._rest_since is None:
            self._rest_since = obs.t
        return obs.t - self._rest_since >= o.rest_s

    def completed(self, trace: Sequence[Observation] | None = None) -> list[Reach]:
        """The reaches completed in ``trace`` (default: the samples so far), labelled from the samples."""
        trace = tuple(self.observations if trace is None else trace)
        labelled = label_reaches(trace, self.goals, stop_speed=0.1)
        times = np.array([o.t for o in trace])
        out = []
        for lab in labelled:
            start = int(np.searchsorted(times, lab.t_start - 1e-9))
            end = int(np.searchsorted(times, lab.t_end + 1e-9, side="right"))
            if end > start:
                gaze = any(o.gaze is not None for o in trace[start:end])
                out.append(Reach(SessionCondition("adapt", gaze), tuple(self.goals), lab.goal, trace, start, end))
        return out

    def _adapt(self, t: float) -> None:
        """At a rest: take a finished background tuning's outcome, then start (or run) the next one."""
        if self._worker is not None and not self._worker.is_alive():
            self._worker, outcome = None, self._outcome
            self._take(t, outcome)
        if self._worker is not None:
            return
        if self.background:
            self._worker = threading.Thread(target=self._tune, args=(tuple(self.observations),), daemon=True)
            self._worker.start()
        else:
            self._tune(tuple(self.observations))
            self._take(t, self._outcome)

    def _tune(self, trace: tuple[Observation, ...]) -> None:
        """Label ``trace``'s reaches and, when enough are new, tune; the outcome (reaches, candidate,
        held-out scores before and after) is left in ``_outcome`` (None: no tuning this time)."""
        o, self._outcome = self.options, None
        reaches = self.completed(trace)
        if len(reaches) < o.min_reaches or len(reaches) - self._tuned_at < (o.every if self._tuned_at else 0):
            return
        self._tuned_at = len(reaches)
        tune, held = reaches[0::2], reaches[1::2]
        spec = dataclasses.replace(o.spec, base=self.preset)
        base = Entry("adaptive", preset=self.preset, params=self.params)
        candidate = fit(base, tune, spec, spec.seed + len(self.changes))
        before = spec.objective(summarise(scored(base, {}, held))[0])
        after = spec.objective(summarise(scored(base, candidate, held))[0])
        self._outcome = (len(reaches), candidate, before, after)

    def _take(self, t: float, outcome: tuple | None) -> None:
        """Switch to a tuning's candidate where it won held out by the margin."""
        if outcome is None:
            return
        reaches, candidate, before, after = outcome
        if after >= before + self.options.margin:
            self.params = {**self.params, **candidate}
            self.changes.append(ParamChange(t, reaches, dict(self.params), before, after))
            self._switch()

    def wait(self) -> None:
        """Let a background tuning finish (its outcome is taken at the next rest)."""
        if self._worker is not None:
            self._worker.join()

    def _switch(self) -> None:
        """A new estimator with the adapted parameters, warmed on the last ``warm_s`` of samples."""
        self.estimator = GoalEstimator(self.goals, self.preset, **self.params)
        t_end = self.observations[-1].t
        for past in self.observations:
            if past.t >= t_end - self.options.warm_s:
                self.estimator.update(past)
