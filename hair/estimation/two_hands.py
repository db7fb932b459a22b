"""Both hands: one goal estimate per hand, reported for the hand that is reaching.

An HMD tracks both hands, and a worker reaches with either. :class:`TwoHandEstimator` runs one
:class:`~hair.estimation.GoalEstimator` per hand (the same goals and parameters; both see the same HMD
pose and gaze) and reports the estimate of the *active* hand: the one that moves, measured over the last
``window_s`` seconds. The other hand takes over only once it clearly moves (its speed :data:`MOVING_T`
standard errors above zero, and above ``min_speed``) and 1.5 times faster than the active hand
(:data:`TAKE_OVER`), so a hand resting on a goal (holding a part) while the other reaches does not mask
the reach, and two resting hands do not trade places on tracking noise.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from hair.errors import InvalidInputError
from hair.estimation.estimator import GoalEstimator
from hair.estimation.params import EstimatorParams
from hair.types import HANDS, Estimate, Goal, Observation, check_number

__all__ = ["HANDS", "MOVING_T", "TAKE_OVER", "HandSelector", "TwoHandEstimator", "left_view"]

TAKE_OVER = 1.5
"""How many times faster than the active hand the other must move to take over."""
MOVING_T = 5.0
"""The t value of its motion (speed over its standard error) above which a hand is taken to move: a
still hand's exceeds it about once in 10^5 samples, whatever the tracking noise."""

# HANDS (hair.types) is the order :attr:`TwoHandEstimator.estimators` holds them in.

class _Activity:
    """Whether and how fast a hand moves: the least-squares slope of its position over the last
    ``window_s`` seconds, and how many standard errors that slope is from zero (its t value, from the
    fit's residuals, so it needs no noise level set by hand). Tracking noise averages out over the
    window; a still hand's t value stays near 1.6, a moving hand's grows with its speed. 0 and 0 until
    the window is full, after the start and after every tracking loss.

    The fit keeps running sums (O(1) per sample, plain floats) relative to a reference sample; every
    ``_REBUILD`` samples the reference moves up to the window's oldest sample and the sums are rebuilt,
    so that neither large times nor rounding over a long session can pile up."""

    _REBUILD = 512

    def __init__(self, window_s: float) -> None:
        self.window_s = window_s
        self._track: deque[tuple[float, float, float, float]] = deque()  # (t, x, y, z), absolute
        self._rebuild()

    def _rebuild(self) -> None:
        track = self._track
        self._ref = track[0] if track else (0.0, 0.0, 0.0, 0.0)
        self._sums = [0.0] * 12  # n; sum of t, t^2; of x, y, z; of t*x, t*y, t*z; of x^2, y^2, z^2
        self._since = 0
        for sample in track:
            self._add(sample, 1.0)

    def _add(self, sample: tuple[float, float, float, float], sign: float) -> None:
        r = self._ref
        t, x, y, z = sample[0] - r[0], sample[1] - r[1], sample[2] - r[2], sample[3] - r[3]
        s = self._sums
        for k, v in enumerate((1.0, t, t * t, x, y, z, t * x, t * y, t * z, x * x, y * y, z * z)):
            s[k] += sign * v

    def update(self, t: float, point: np.ndarray | None) -> tuple[float, float]:
        """Fold in a sample (None: the hand is lost) and return its speed [m/s] and t value."""
        track = self._track
        if point is None:
            if track:
                track.clear()
                self._rebuild()
            return 0.0, 0.0
        x, y, z = point.tolist()
        track.append((t, x, y, z))
        self._add(track[-1], 1.0)
        while t - track[0][0] > self.window_s:
            self._add(track.popleft(), -1.0)
        self._since += 1
        if self._since >= self._REBUILD:
            self._rebuild()
        n = len(track)
        if n < 4 or t - track[0][0] < 0.8 * self.window_s:
            return 0.0, 0.0
        s = self._sums
        mt = s[1] / n
        sxx = s[2] - n * mt * mt
        if sxx <= 0.0:
            return 0.0, 0.0
        speed2 = sse = 0.0
        for c in range(3):
            mc = s[3 + c] / n
            sxy = s[6 + c] - n * mt * mc
            syy = s[9 + c] - n * mc * mc
            speed2 += (sxy / sxx) ** 2
            sse += max(syy - sxy * sxy / sxx, 0.0)
        speed = math.sqrt(speed2)
        sigma2 = sse / (3 * (n - 2))  # residual variance per coordinate
        return speed, speed / math.sqrt(sigma2 / sxx) if sigma2 > 0.0 else math.inf


def left_view(obs: Observation) -> Observation:
    """The observation as the left hand's: its point in ``hand``, the same HMD pose and gaze."""
    return Observation(obs.t, obs.left_hand, obs.head, obs.gaze)


class HandSelector:
    """Which hand is the active one, sample by sample: the take-over rule of :class:`TwoHandEstimator`
    on its own, so that anything that reads one hand (a peer estimator, say) can follow the same hand.

    Args:
        window_s: Time span [s] over which a hand's speed is measured (> 0).
        min_speed: Speed [m/s] the other hand must exceed to take over (>= 0).
    """

    def __init__(self, window_s: float = 0.25, min_speed: float = 0.1) -> None:
        self.window_s = check_number(window_s, "window_s", 0.0, low_open=True)
        self.min_speed = check_number(min_speed, "min_speed", 0.0)
        self.reset()

    def reset(self) -> None:
        """Forget both hands' motion; the right hand is active again."""
        self._activity = (_Activity(self.window_s), _Activity(self.window_s))
        self.active = 0

    def update(self, t: float, right: np.ndarray | None, left: np.ndarray | None) -> int:
        """Fold in both hands' points at time ``t`` (None: that hand is lost) and return the index of the
        active hand in :data:`HANDS` (0 right, 1 left)."""
        motion = (self._activity[0].update(t, right), self._activity[1].update(t, left))
        (mine, _), (speed, t_value) = motion[self.active], motion[1 - self.active]
        if t_value > MOVING_T and speed > max(self.min_speed, TAKE_OVER * mine):
            self.active = 1 - self.active
        return self.active

    def run(self, observations: Sequence[Observation]) -> np.ndarray:
        """The active hand's index at every sample of a trace (``hand`` right, ``left_hand`` left)."""
        return np.array([self.update(o.t, o.hand, o.left_hand) for o in observations], dtype=int)


class TwoHandEstimator:
    """Goal estimates for both hands, reported for the active one (the module docstring says which).

    Args:
        goals: The goal objects, as for :class:`GoalEstimator`.
        preset: Parameter preset of both hands' estimators.
        window_s: Time span [s] over which a hand's speed is measured (> 0).
        min_speed: Speed [m/s] the other hand must exceed to take over (>= 0).
        **params: Estimator parameter overrides, as for :class:`GoalEstimator`.

    The interface is GoalEstimator's (``update``, ``run``, ``path``, ``add_goal``, ``remove_goal``,
    ``move_goal``, ``reset``, ``goal_ids``, ``labels``, ``estimate``); every Estimate names its hand
    (:attr:`Estimate.hand`).
    """

    def __init__(self, goals: Iterable[Goal] = (), preset: str = "hair", window_s: float = 0.25,
                 min_speed: float = 0.1, **params: Any) -> None:
        self._selector = HandSelector(window_s, min_speed)
        goals = tuple(goals)
        self.estimators: tuple[GoalEstimator, GoalEstimator] = (
            GoalEstimator(goals, preset, **params), GoalEstimator(goals, preset, **params))
        self.preset = preset
        self.reset()

    @classmethod
    def like(cls, estimator: GoalEstimator, **kwargs: Any) -> TwoHandEstimator:
        """A two-hand estimator with ``estimator``'s goals, preset and parameters (``kwargs``: window_s,
        min_speed), for a trace that turns out to carry the left hand too."""
        params = dataclasses.asdict(estimator.params)
        return cls(estimator.goals, estimator.preset, **kwargs, **params)

    @staticmethod
    def wanted(observations: Iterable[Observation]) -> bool:
        """Whether a trace tracks the left hand (then a TwoHandEstimator reads it whole)."""
        return any(o.left_hand is not None for o in observations)

    @property
    def window_s(self) -> float:
        """Time span [s] over which a hand's speed is measured."""
        return self._selector.window_s

    @property
    def min_speed(self) -> float:
        """Speed [m/s] the other hand must exceed to take over."""
        return self._selector.min_speed

    @property
    def params(self) -> EstimatorParams:
        """The parameters both hands' estimators share."""
        return self.estimators[0].params

    @property
    def goals(self) -> tuple[Goal, ...]:
        return self.estimators[0].goals

    @property
    def goal_ids(self) -> tuple[str, ...]:
        return self.estimators[0].goal_ids

    @property
    def labels(self) -> tuple[str, ...]:
        return self.estimators[0].labels

    @property
    def active(self) -> str:
        """The hand whose estimate is reported: ``"right"`` or ``"left"``."""
        return HANDS[self._selector.active]

    @property
    def estimate(self) -> Estimate:
        """The active hand's latest estimate."""
        return self.estimators[self._selector.active].estimate._replace(hand=self.active)

    def path(self) -> list[str]:
        """The active hand's most probable state sequence (see :meth:`GoalEstimator.path`)."""
        return self.estimators[self._selector.active].path()

    def add_goal(self, goal: Goal) -> None:
        """Add a goal to both hands' estimators (see :meth:`GoalEstimator.add_goal`)."""
        for est in self.estimators:  # the first raises on a bad goal before either changes
            est.add_goal(goal)

    def remove_goal(self, goal_id: str) -> None:
        """Remove a goal from both hands' estimators (see :meth:`GoalEstimator.remove_goal`)."""
        for est in self.estimators:
            est.remove_goal(goal_id)

    def move_goal(self, goal: Goal) -> None:
        """Move a goal for both hands' estimators (see :meth:`GoalEstimator.move_goal`)."""
        for est in self.estimators:
            est.move_goal(goal)

    def reset(self) -> None:
        """Forget everything observed, for both hands; the right hand is active again."""
        for est in self.estimators:
            est.reset()
        self._selector.reset()

    def update(self, obs: Observation) -> Estimate:
        """Fold in one observation (``hand`` the right hand, ``left_hand`` the left) for both hands and
        return the active hand's estimate."""
        if not isinstance(obs, Observation):
            raise InvalidInputError(f"update expects an Observation, got {obs!r}")
        right, left = self.estimators
        estimates = (right.update(obs), left.update(left_view(obs)))
        return estimates[self._selector.update(obs.t, obs.hand, obs.left_hand)]._replace(hand=self.active)

    def run(self, observations: Sequence[Observation]) -> list[Estimate]:
        """:meth:`update` over a whole trace."""
        return [self.update(obs) for obs in observations]
