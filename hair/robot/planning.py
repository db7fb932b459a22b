"""Jerk-limited joint trajectories with Ruckig: moves to a target, and stops (velocity to zero).

Both start from a full state (position, velocity, acceleration), so a plan can replace another mid-motion
without a jump in acceleration. Ruckig's error results become :class:`PlanningError` naming the result.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from ruckig import (
    ControlInterface,
    InputParameter,
    Result,
    Ruckig,
    RuckigError,
    Trajectory,
)

from hair.errors import HairError, InvalidInputError
from hair.robot.ur5 import ARM_JOINTS

__all__ = ["JointLimits", "JointState", "JointTrajectory", "PlanningError", "StopPredictor", "plan_move", "plan_stop",
           "plan_velocity"]

DOF = len(ARM_JOINTS)


class PlanningError(HairError):
    """Ruckig could not compute a trajectory."""


def _vec(value, name: str) -> np.ndarray:
    try:
        arr = np.broadcast_to(np.asarray(value, dtype=float), (DOF,)).copy()
    except ValueError as exc:
        raise InvalidInputError(f"{name} must be one value or {DOF} values, got {value!r}") from exc
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise InvalidInputError(f"{name} must be {DOF} finite values > 0, got {value!r}")
    return arr


@dataclass(frozen=True)
class JointLimits:
    """Per-joint velocity [rad/s], acceleration [rad/s^2] and jerk [rad/s^3] limits.

    Defaults are a UR5-like collaborative setting: 2 rad/s (the UR5 allows 3.15), 4 rad/s^2, 40 rad/s^3.
    """

    velocity: np.ndarray = field(default_factory=lambda: np.full(DOF, 2.0))
    acceleration: np.ndarray = field(default_factory=lambda: np.full(DOF, 4.0))
    jerk: np.ndarray = field(default_factory=lambda: np.full(DOF, 40.0))

    def __post_init__(self) -> None:
        for name in ("velocity", "acceleration", "jerk"):
            object.__setattr__(self, name, _vec(getattr(self, name), f"JointLimits.{name}"))

    def slowed(self, scale: float) -> JointLimits:
        """These limits with the velocity limit times ``scale`` (in (0, 1]): the safety layer's speed scaling."""
        if not (isinstance(scale, (int, float)) and 0.0 < scale <= 1.0):
            raise InvalidInputError(f"speed scale must be in (0, 1], got {scale!r}")
        return self if scale == 1.0 else JointLimits(self.velocity * scale, self.acceleration, self.jerk)


class JointState(NamedTuple):
    """Joint positions [rad], velocities [rad/s] and accelerations [rad/s^2], each shape (6,)."""

    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray

    @classmethod
    def at_rest(cls, q) -> JointState:
        q = np.asarray(q, float)
        return cls(q.copy(), np.zeros(DOF), np.zeros(DOF))


class JointTrajectory:
    """A Ruckig trajectory: its state at any time from 0 (held at the end after ``duration``)."""

    def __init__(self, trajectory: Trajectory, kind: str) -> None:
        self._traj = trajectory
        self.kind = kind
        self.protective = False  # a stop planned at the safety layer's stop limits (Supervisor.stop)
        self.duration = float(trajectory.duration)
        self.final = self.at(self.duration)

    def at(self, t: float) -> JointState:
        t = min(max(t, 0.0), self.duration)
        q, dq, ddq = self._traj.at_time(t)
        return JointState(np.asarray(q), np.asarray(dq), np.asarray(ddq))

    def states(self, times) -> tuple[np.ndarray, np.ndarray]:
        """Positions and velocities at each of ``times`` (each (n, 6)): a servo's targets over many steps."""
        at, end = self._traj.at_time, self.duration
        rows = [at(min(max(t, 0.0), end)) for t in times]
        return np.array([r[0] for r in rows]), np.array([r[1] for r in rows])


def _input(start: JointState, limits: JointLimits) -> InputParameter:
    for name, value in zip(("q", "dq", "ddq"), start):
        arr = np.asarray(value, float)
        if arr.shape != (DOF,) or not np.all(np.isfinite(arr)):
            raise InvalidInputError(f"start.{name} must be {DOF} finite values, got {value!r}")
    inp = InputParameter(DOF)
    inp.current_position = np.asarray(start.q, float).tolist()
    inp.current_velocity = np.asarray(start.dq, float).tolist()
    inp.current_acceleration = np.asarray(start.ddq, float).tolist()
    inp.max_velocity = limits.velocity.tolist()
    inp.max_acceleration = limits.acceleration.tolist()
    inp.max_jerk = limits.jerk.tolist()
    return inp


def _calculate(inp: InputParameter, kind: str) -> JointTrajectory:
    traj = Trajectory(DOF)
    try:
        result = Ruckig(DOF).calculate(inp, traj)
    except RuckigError as exc:  # Ruckig's Python binding throws on input it rejects outright
        raise PlanningError(f"Ruckig rejected the input of the {kind}: {str(exc).strip() or 'ErrorInvalidInput'}") from exc
    if result not in (Result.Working, Result.Finished):
        raise PlanningError(f"Ruckig could not plan the {kind}: {result.name}")
    return JointTrajectory(traj, kind)


def plan_move(start: JointState, target_q, limits: JointLimits) -> JointTrajectory:
    """Time-optimal jerk-limited move from ``start`` to rest at ``target_q`` (shape (6,))."""
    target = np.asarray(target_q, float)
    if target.shape != (DOF,) or not np.all(np.isfinite(target)):
        raise InvalidInputError(f"target_q must be {DOF} finite joint angles, got {target_q!r}")
    inp = _input(start, limits)
    inp.target_position = target.tolist()
    inp.target_velocity = [0.0] * DOF
    inp.target_acceleration = [0.0] * DOF
    return _calculate(inp, "move")


class StopPredictor:
    """Ruckig's jerk-limited stop from a state, its duration and where it ends, without building a
    trajectory object per call: the safety layer asks at every HMD sample. The same stop as
    :func:`plan_stop`."""

    def __init__(self, limits: JointLimits) -> None:
        self._inp = _input(JointState.at_rest(np.zeros(DOF)), limits)
        self._inp.control_interface = ControlInterface.Velocity
        self._inp.target_velocity = [0.0] * DOF
        self._inp.target_acceleration = [0.0] * DOF
        self._ruckig, self._traj = Ruckig(DOF), Trajectory(DOF)

    def __call__(self, state: JointState) -> tuple[float, np.ndarray]:
        """Duration [s] of the stop from ``state`` and the joint angles it ends at [rad]."""
        inp = self._inp
        inp.current_position, inp.current_velocity, inp.current_acceleration = state.q, state.dq, state.ddq
        result = self._ruckig.calculate(inp, self._traj)
        if result not in (Result.Working, Result.Finished):
            raise PlanningError(f"Ruckig could not plan the stop: {result.name}")
        duration = float(self._traj.duration)
        return duration, np.asarray(self._traj.at_time(duration)[0])

    def at(self, t: float) -> np.ndarray:
        """The joint angles [rad] ``t`` seconds into the latest stop."""
        return np.asarray(self._traj.at_time(min(max(t, 0.0), float(self._traj.duration)))[0])


def plan_stop(start: JointState, limits: JointLimits) -> JointTrajectory:
    """Jerk-limited stop from ``start``: Ruckig's velocity interface to zero velocity and acceleration."""
    inp = _input(start, limits)
    inp.control_interface = ControlInterface.Velocity
    inp.target_velocity = [0.0] * DOF
    inp.target_acceleration = [0.0] * DOF
    return _calculate(inp, "stop")


def plan_velocity(start: JointState, target_dq, limits: JointLimits, duration: float) -> JointTrajectory:
    """Jerk-limited change from ``start`` to the joint velocities ``target_dq`` (shape (6,), within the
    velocity limits), taking at least ``duration`` [s]: a velocity command held for one control period
    (Ruckig's velocity interface, its minimum duration)."""
    target = np.asarray(target_dq, float)
    if target.shape != (DOF,) or not np.all(np.isfinite(target)):
        raise InvalidInputError(f"target_dq must be {DOF} finite joint velocities, got {target_dq!r}")
    if np.any(np.abs(target) > limits.velocity + 1e-9):
        raise InvalidInputError(f"target_dq {target.round(4).tolist()} exceeds the velocity limits "
                                f"{limits.velocity.round(4).tolist()} rad/s")
    if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration > 0):
        raise InvalidInputError(f"duration must be a time > 0 [s], got {duration!r}")
    inp = _input(start, limits)
    inp.control_interface = ControlInterface.Velocity
    inp.target_velocity = target.tolist()
    inp.target_acceleration = [0.0] * DOF
    inp.minimum_duration = float(duration)
    return _calculate(inp, "velocity")
