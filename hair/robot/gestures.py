"""The worker's hand gestures to the supervisor: the stop gesture (or a flinch) stops the arm until the
hand has been seen doing anything else for ``release_s``; a goal pointed at for ``point_hold_s`` is the
goal the worker points the arm to. The workcell's coworker and a live cell (:mod:`hair.live.intent`)
share it."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from hair.robot.supervisor import RobotConfig, Supervisor
from hair.types import Action

__all__ = ["Gestures"]


class Gestures:
    """The stop gesture's and the pointing's state for one supervisor; ``goal_points``: the goals the arm
    works at and where they are."""

    def __init__(self, supervisor: Supervisor, config: RobotConfig, goal_points: Mapping[str, np.ndarray]) -> None:
        self.supervisor, self.config, self.goal_points = supervisor, config, dict(goal_points)
        self.stopped = False  # the arm is stopped by the worker's stop gesture
        self._release_since: float | None = None
        self.stops: list[float] = []  # times the stop gesture stopped the arm
        self._candidate: str | None = None
        self._since = 0.0

    def pointing(self, t: float, goal: str | None) -> str | None:
        """The goal the worker has pointed at for ``point_hold_s``, or None; ``goal`` is the one pointed at
        now (:func:`hair.estimation.actions.pointed_goal` of the pointing hand's ray among
        :attr:`goal_points`, None where no hand points)."""
        if goal != self._candidate:
            self._candidate, self._since = goal, t
        if goal is not None and t - self._since >= self.config.point_hold_s - 1e-9:
            return goal
        return None

    def gesture(self, t: float, action: Action) -> None:
        """Stop on the stop gesture; resume once the hand has been seen doing anything else for
        ``release_s`` (a lost hand keeps the arm stopped). The gesture holds its own stop (owner
        ``gesture``), so it is registered while a protective stop or an operator's holds the arm, and its
        release resumes only itself: another's stop is never resumed here."""
        if action.label == "stop":
            self._release_since = None
            if not self.stopped:  # the gesture's own stop, registered even while another holds the arm
                self.stopped = True
                self.stops.append(t)
                self.supervisor.stop(t, "the worker flinched" if action.flinch else "stop gesture", by="gesture")
            return
        if not self.stopped:
            return
        if not action.seen:
            self._release_since = None
            return
        if self._release_since is None:
            self._release_since = t
        if t - self._release_since >= self.config.release_s - 1e-9:
            self.stopped = False
            self._release_since = None
            self.supervisor.resume(t, by="gesture")
