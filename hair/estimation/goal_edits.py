"""Goals that change between updates (:class:`~hair.estimation.GoalEstimator`'s ``add_goal``,
``remove_goal``, ``move_goal``): a part the robot brings, one the worker takes away, one moved or detected
again. The belief, the φ window and the origin evidence keep the goals that stay and start the new ones
from nothing, so a live cell can change its goals without restarting the estimate.

A mixin of :class:`~hair.estimation.GoalEstimator`: it uses the estimator's decoders and windows.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from hair.errors import InvalidInputError, UnknownNameError
from hair.types import Goal

__all__ = ["GoalEdits"]


class GoalEdits:
    """``add_goal``, ``remove_goal`` and ``move_goal`` for :class:`~hair.estimation.GoalEstimator`."""

    def _change_goals(self, goals: tuple[Goal, ...], keep: list[int], added: int) -> None:
        self._catch_up()
        self._goals = goals
        self._refresh_goal_arrays()
        self._viterbi.resize(keep, added)
        if self._forward is not None:
            self._forward.resize(keep, added)
        pad = [0.0] * added
        self._window = deque(([row[k] for k in keep] + pad for row in self._window), maxlen=self._window.maxlen)
        self._counts = [self._counts[k] for k in keep] + [0] * added
        self._origin.resize(keep, added)
        v = np.concatenate([self._last.validation[keep], np.full(added, np.nan)])
        self._last = self._belief(self._last.t, False, v, self._last.phi)

    def add_goal(self, goal: Goal) -> None:
        """Add a goal between updates; it starts with probability 0 and gains mass through unknown."""
        if not isinstance(goal, Goal):
            raise InvalidInputError(f"add_goal expects a Goal, got {goal!r}")
        if goal.id in self._ids:
            raise InvalidInputError(f"goal id {goal.id!r} already exists; goals: {list(self._ids)}")
        self.params.transition.check(len(self._goals) + 1)
        self._change_goals((*self._goals, goal), list(range(len(self._goals))), 1)

    def remove_goal(self, goal_id: str) -> None:
        """Remove a goal between updates; mass only it held moves to unknown."""
        if goal_id not in self._ids:
            raise UnknownNameError(f"no goal {goal_id!r} to remove; goals: {list(self._ids)}")
        i = self._ids.index(goal_id)
        keep = [k for k in range(len(self._goals)) if k != i]
        self._change_goals(tuple(self._goals[k] for k in keep), keep, 0)

    def move_goal(self, goal: Goal) -> None:
        """Give an existing goal (by ``goal.id``) a new position between updates, e.g. a part the robot
        or the worker moved, or a goal detected again: its probability and history stay; evidence from
        the next update on is about the new position."""
        if not isinstance(goal, Goal):
            raise InvalidInputError(f"move_goal expects a Goal, got {goal!r}")
        if goal.id not in self._ids:
            raise UnknownNameError(f"no goal {goal.id!r} to move; goals: {list(self._ids)}")
        self._catch_up()
        i = self._ids.index(goal.id)
        self._goals = (*self._goals[:i], goal, *self._goals[i + 1:])
        self._refresh_goal_arrays()
