"""One reading of the HMD: the goal estimate and each tracked hand's action, from one Observation.

"An estimator plus one action classifier per hand, one or two hands" is what every consumer of HMD data
assembles; :class:`HmdReader` is that assembly, so a live stream, a replayed trace and the closed loop read
the HMD alike. Numpy only (a long trace's ``run`` takes the estimator's compiled kernel, numba).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from hair.errors import InvalidInputError
from hair.estimation.actions import ActionClassifier
from hair.estimation.estimator import GoalEstimator
from hair.estimation.two_hands import TwoHandEstimator
from hair.types import HANDS, Action, Estimate, Observation

__all__ = ["HANDS", "HmdReader", "Reading"]


class Reading(NamedTuple):
    """What one HMD sample says: the goal estimate and, by hand (``right``, ``left``), the hand action
    of each hand whose action is read."""

    estimate: Estimate
    actions: dict[str, Action]


class HmdReader:
    """The goal estimator (a :class:`TwoHandEstimator` when the left hand is tracked) and one
    :class:`ActionClassifier` per hand in ``actions``.

    Args:
        estimator: The goal estimator; a GoalEstimator becomes a TwoHandEstimator like it with
            ``two_hands``.
        two_hands: Whether the left hand is tracked too.
        actions: The hands whose actions are read (from their 21 keypoints), a subset of :data:`HANDS`.
    """

    def __init__(self, estimator: GoalEstimator | TwoHandEstimator, two_hands: bool = False,
                 actions: Sequence[str] = ("right",)) -> None:
        unknown = [h for h in actions if h not in HANDS]
        if unknown:
            raise InvalidInputError(f"actions: hands must be among {list(HANDS)}, got {unknown}")
        if two_hands and isinstance(estimator, GoalEstimator):
            estimator = TwoHandEstimator.like(estimator)
        self.estimator = estimator
        self.classifiers = {h: ActionClassifier(hand=h) for h in HANDS if h in actions}

    @classmethod
    def for_trace(cls, estimator: GoalEstimator | TwoHandEstimator, observations: Sequence[Observation]) -> HmdReader:
        """A reader for a recorded trace: two hands if it tracks the left hand, the action of each hand
        whose keypoints it holds."""
        actions = [h for h in HANDS if any(o.joints(h) is not None for o in observations)]
        return cls(estimator, TwoHandEstimator.wanted(observations), actions)

    @property
    def labels(self) -> tuple[str, ...]:
        return self.estimator.labels

    @property
    def goals(self):
        return self.estimator.goals

    def update(self, obs: Observation, head: np.ndarray | None = None) -> Reading:
        """Fold in one sample. ``head``: the HMD position for the hand actions when the observation
        carries none (a cell that tracks the head but gives the estimator no gaze)."""
        estimate = self.estimator.update(obs)
        where = obs.head if head is None else head
        actions = {h: c.update(obs.t, obs.joints(h), where) for h, c in self.classifiers.items()}
        return Reading(estimate, actions)

    def run(self, observations: Sequence[Observation]) -> list[Reading]:
        """A whole trace (the estimator's batch form; equal to :meth:`update` sample by sample)."""
        estimates = self.estimator.run(observations)
        per_hand = {h: c.run([(o.t, o.joints(h), o.head) for o in observations]) for h, c in self.classifiers.items()}
        return [Reading(e, {h: a[k] for h, a in per_hand.items()}) for k, e in enumerate(estimates)]
