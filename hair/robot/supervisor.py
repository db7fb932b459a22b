"""The robot's supervisor at the HMD rate, fed by the estimator (the paper's interaction tests): the lock
rule on the estimate, the schedule's motions (move, choose the next goal, halt, stop and resume with
their owners, speed scaling, a policy's commands), and the configured behaviour
(:mod:`hair.robot.behaviours`: ``yield``, ``assist``, ``ignore``), which decides with them.

Motions start ``preview_s`` after they are decided, so the ghost can show them first; safety motions
(stops, leaving a goal the worker heads for) start at once. :meth:`Supervisor.stop` and
:meth:`Supervisor.resume` are the hooks for a stop gesture or an operator.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from hair.errors import InvalidInputError, UnknownNameError
from hair.robot.behaviours import BEHAVIOURS, behaviour
from hair.robot.modes import ArmMode
from hair.robot.planning import JointLimits, plan_move, plan_stop, plan_velocity
from hair.robot.safety import SafetyConfig
from hair.robot.schedule import ArmSchedule, Hold
from hair.types import Estimate

__all__ = ["BEHAVIOURS", "RobotConfig", "RobotEvent", "Supervisor"]



@dataclass(frozen=True)
class RobotConfig:
    """The arm's behaviour and its parameters.

    Attributes:
        behaviour: ``yield``, ``assist`` or ``ignore``.
        preview_s: How far the ghost runs ahead of the real arm [s].
        hover_m: Height of the tool above a goal's grasp point at the arm's goal pose [m].
        dwell_s: Time spent at a goal before the next (yield, ignore) [s].
        lock_threshold: None: the worker's goal is the estimate's MAP state when that is a goal.
            Otherwise the probability a goal must hold for ``lock_hold_s`` to count.
        lock_hold_s: See ``lock_threshold`` [s].
        conflict_radius_m: Hand and tool both this close to the same goal count as a conflict [m].
        limits: Joint velocity, acceleration and jerk limits.
        stop_gesture: The worker's stop gesture stops the arm (jerk-limited) until the hand is seen
            doing anything else for ``release_s``.
        release_s: See ``stop_gesture`` [s].
        point_hold_s: With ``assist``, pointing at a goal for this long [s] sends the arm there.
        avoid_hands: With ``yield``, a goal a measured hand is within ``conflict_radius_m`` of is the
            worker's too (``occupied``), whatever the estimate says: a hand resting on a part while the
            gaze, or the other hand, has moved on.
        keep_clear_m: With ``yield``, a goal within this distance [m] of the worker's predicted path
            (the measured hand to the estimated goal) is the worker's too: the arm picks work away from
            where the worker will be, so the safety layer has to slow or stop it less. 0: off.
        safety: The safety layer between this supervisor and the arm (:mod:`hair.robot.safety`);
            mode ``off`` measures without acting.
        goals: The goals the arm works at (None: every goal of the layout); the worker's estimate
            covers every goal all the same.
    """

    behaviour: str = "yield"
    preview_s: float = 0.5
    hover_m: float = 0.10
    dwell_s: float = 0.5
    lock_threshold: float | None = None
    lock_hold_s: float = 0.0
    conflict_radius_m: float = 0.15
    limits: JointLimits = field(default_factory=JointLimits)
    stop_gesture: bool = True
    release_s: float = 0.5
    point_hold_s: float = 0.3
    avoid_hands: bool = True
    keep_clear_m: float = 0.0
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    goals: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        if self.goals is not None and (not isinstance(self.goals, tuple) or not self.goals
                                       or not all(isinstance(g, str) for g in self.goals)):
            raise InvalidInputError(f"goals must be None or a non-empty tuple of goal names, got {self.goals!r}")
        if self.behaviour not in BEHAVIOURS:
            raise InvalidInputError(f"behaviour must be one of {list(BEHAVIOURS)}, got {self.behaviour!r}")
        for name in ("stop_gesture", "avoid_hands"):
            if not isinstance(getattr(self, name), bool):
                raise InvalidInputError(f"{name} must be True or False, got {getattr(self, name)!r}")
        if not isinstance(self.safety, SafetyConfig):
            raise InvalidInputError(f"safety must be a SafetyConfig, got {self.safety!r}")
        for name in ("preview_s", "hover_m", "dwell_s", "lock_hold_s", "conflict_radius_m", "release_s",
                     "point_hold_s", "keep_clear_m"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise InvalidInputError(f"{name} must be a finite number >= 0, got {value!r}")
        if self.lock_threshold is not None and not 0.0 < self.lock_threshold <= 1.0:
            raise InvalidInputError(f"lock_threshold must be None or in (0, 1], got {self.lock_threshold!r}")


class RobotEvent(NamedTuple):
    """Something the robot did: ``kind`` is one of chosen, reached, yielded (gave up its goal to the
    worker), cleared (hurried out of the worker's goal), held, stopped, resumed."""

    t: float
    kind: str
    goal: str | None
    detail: str = ""


class Supervisor:
    """Turns estimates into arm motions on an :class:`ArmSchedule`.

    Args:
        config: Behaviour and parameters.
        goal_q: Joint angles of the hover pose above each goal (from IK), by goal id.
        schedule: The arm's schedule, starting where the arm is.
        rng: The generator of the random goal order.
    """

    def __init__(self, config: RobotConfig, goal_q: dict[str, np.ndarray], schedule: ArmSchedule,
                 rng: np.random.Generator, in_the_way=None, retreat_q: dict[str, np.ndarray] | None = None) -> None:
        if not goal_q:
            raise InvalidInputError("the supervisor needs at least one goal pose")
        self.config = config
        self.goal_q = goal_q
        self.schedule = schedule
        self._rng = rng
        self._ids = list(goal_q)
        self.events: list[RobotEvent] = []
        self.goal: str | None = None  # the goal the arm is moving to or dwelling at
        self.mode = ArmMode.IDLE  # idle, moving, dwelling, stopping, holding, retreating, velocity (a policy)
        self.dwell_until = 0.0
        self._stops: dict[str, str] = {}  # who holds the arm stopped -> why (operator, gesture, safety)
        self.speed = 1.0  # the safety layer's scale of the velocity limits
        self._candidate: str | None = None
        self._candidate_since = 0.0
        self._last_drawn: str | None = None
        # in_the_way(q, goal) -> bool: would the arm at joint angles q be in the worker's way at goal?
        self.in_the_way = in_the_way or (lambda q, goal: False)
        # retreat_q[goal]: a pose straight above the goal's hover pose, the quickest way out of its zone.
        self.retreat_q = retreat_q or {}
        self.behaviour = behaviour(config.behaviour)

    # -- the worker's goal -----------------------------------------------------------------------
    def human_goal(self, t: float, estimate: Estimate) -> str | None:
        """The goal the worker is taken to head for under the lock rule, or None."""
        cfg = self.config
        if cfg.lock_threshold is None:
            candidate = estimate.goal
        else:
            g = len(estimate.goal_ids)
            k = int(np.argmax(estimate.probs[:g])) if g else -1
            candidate = estimate.goal_ids[k] if g and estimate.probs[k] >= cfg.lock_threshold else None
        if candidate != self._candidate:
            self._candidate, self._candidate_since = candidate, t
        if candidate is not None and t - self._candidate_since + 1e-9 >= cfg.lock_hold_s:
            return candidate
        return None

    # -- motions ---------------------------------------------------------------------------------
    def event(self, t: float, kind: str, goal: str | None, detail: str = "") -> None:
        self.events.append(RobotEvent(round(t, 6), kind, goal, detail))

    def limits(self) -> JointLimits:
        """The limits moves are planned with now: the configured ones, slowed by :attr:`speed`."""
        return self.config.limits.slowed(self.speed)

    def move_to(self, t: float, goal: str, preview: float, kind: str = "chosen") -> None:
        t0 = t + preview
        traj = plan_move(self.schedule.state(t0), self.goal_q[goal], self.limits())
        self.schedule.schedule(t0, traj)
        self.goal, self.mode = goal, ArmMode.MOVING
        self.event(t, kind, goal, f"starts at {t0:.3f} s, takes {traj.duration:.2f} s")

    def halt(self, t: float, mode: str, limits: JointLimits | None = None) -> None:
        state = self.schedule.state(t)
        if np.max(np.abs(state.dq)) < 1e-9 and np.max(np.abs(state.ddq)) < 1e-9:
            self.schedule.schedule(t, Hold(state))
        else:
            stop = plan_stop(state, limits or self.config.limits)
            stop.protective = limits is not None
            self.schedule.schedule(t, stop)
        self.mode = mode

    def _next_random(self, exclude: set[str]) -> str | None:
        """The next goal of the seeded random order, never the same twice in a row, skipping ``exclude``."""
        options = [g for g in self._ids if g != self._last_drawn] or self._ids
        for _ in range(8 * len(self._ids)):
            goal = options[int(self._rng.integers(len(options)))]
            self._last_drawn = goal
            if goal not in exclude:
                return goal
            options = [g for g in self._ids if g != goal] or self._ids
        return None

    def choose(self, t: float, exclude: set[str], preview: float) -> None:
        goal = self._next_random(exclude | ({self.goal} if self.goal else set()))
        if goal is None:
            self.halt(t, ArmMode.HOLDING)
            return
        self.move_to(t, goal, preview)

    # -- external control ------------------------------------------------------------------------
    def stop(self, t: float, reason: str = "", by: str = "operator", limits: JointLimits | None = None) -> None:
        """Stop now (jerk-limited, with ``limits`` if given: a protective stop brakes harder than a move
        accelerates) and stay stopped until every stopper (``by``: operator, gesture, safety) resumed."""
        if by in self._stops:
            return
        first = not self._stops
        self._stops[by] = reason
        # A harder stop (a protective one) re-plans a softer stop already under way from the arm's state
        # now: it never runs at the limits of the stop that came first (a gesture's, at the move limits).
        if first or limits is not None:
            self.halt(t, self.mode if self.mode in (ArmMode.DWELLING, ArmMode.HOLDING, ArmMode.IDLE) else ArmMode.STOPPING, limits)
        self.event(t, "stopped", self.goal, reason)

    def resume(self, t: float, by: str = "operator") -> None:
        """Carry on after :meth:`stop` by ``by`` once no one else holds the arm stopped: back to the goal
        the arm was heading for (after the preview)."""
        if self._stops.pop(by, None) is None or self._stops:
            return
        self.event(t, "resumed", self.goal)
        if self.goal is not None and self.mode in (ArmMode.MOVING, ArmMode.STOPPING):
            self.move_to(t, self.goal, self.config.preview_s, kind="chosen")

    @property
    def stopped(self) -> bool:
        return bool(self._stops)

    def stopped_by(self, by: str) -> bool:
        return by in self._stops

    def set_speed(self, t: float, scale: float) -> None:
        """Scale the velocity limits by ``scale`` (in (0, 1]) from ``t`` on: the move running at ``t`` and
        those scheduled after it are re-planned (Ruckig, from the state they start in, to the same
        targets), so the arm slows down or speeds up without a jump; stops are not re-planned."""
        self.config.limits.slowed(scale)  # checks the value
        if abs(scale - self.speed) < 1e-12:
            return
        self.speed = float(scale)
        later = self.schedule.after(t)
        start, seg = self.schedule.segment(t)
        if seg.kind == "move" and t < start + seg.duration:
            self.schedule.schedule(t, plan_move(self.schedule.state(t), seg.final.q, self.limits()))
        for t0, trajectory in later:
            if trajectory.kind == "move":
                self.schedule.schedule(t0, plan_move(self.schedule.state(t0), trajectory.final.q, self.limits()))
            else:
                self.schedule.schedule(t0, trajectory)

    # -- a policy's commands (hair.env) ------------------------------------------------------------
    def command(self, t: float, goal: str | None = None, velocity: np.ndarray | None = None,
                period: float | None = None) -> None:
        """A policy's turn instead of the behaviour's: go to ``goal`` (after the preview; nothing changes
        while the arm already heads for it or dwells at it), or hold (``goal`` None: carry on, no new
        goal), or drive at joint ``velocity`` [rad/s] for ``period`` [s] (slowed by the safety layer's
        :attr:`speed`). While anyone holds the arm stopped, commands wait: the safety layer and the stop
        gesture are never overridden. A move that ends is ``reached``, as under the behaviours."""
        if self.mode == ArmMode.MOVING and t >= self.schedule.end_time():
            self.mode = ArmMode.DWELLING
            self.event(t, "reached", self.goal)
        if self._stops:
            return
        if velocity is not None:
            if period is None:
                raise InvalidInputError("a velocity command needs the period it is held for")
            traj = plan_velocity(self.schedule.state(t), np.asarray(velocity, float) * self.speed, self.limits(), period)
            self.schedule.schedule(t, traj)
            self.goal, self.mode = None, ArmMode.VELOCITY
            return
        if goal is None:
            return
        if goal not in self.goal_q:
            raise UnknownNameError(f"commanded goal {goal!r} is not one of {self._ids}")
        if goal == self.goal and self.mode in (ArmMode.MOVING, ArmMode.DWELLING):
            return
        self.move_to(t, goal, self.config.preview_s)

    # -- the behaviour ---------------------------------------------------------------------------
    def tick(self, t: float, estimate: Estimate, pointed: str | None = None, occupied: Iterable[str] = ()) -> None:
        """One HMD tick: look at the estimate (and, with ``assist``, the goal the worker points at)
        and adjust the schedule through the configured behaviour (:mod:`hair.robot.behaviours`).
        ``occupied``: goals the worker's hands are at (see ``avoid_hands``; the coworker measures them),
        which ``yield`` gives way to as to the estimated goal."""
        human = self.human_goal(t, estimate)
        if self._stops:
            return
        self.behaviour.tick(self, t, human, pointed, occupied)
