"""The robot's intent for a live headset to render: the supervisor of a real cell's arm planning on the
live estimate, and what it means to do next.

Beside a :class:`hair.live.session.LiveSession`, a :class:`RobotIntent` runs the same supervisor as the
workcell's arm (``yield``, ``assist`` or ``ignore``; the stop gesture and pointing as
:class:`hair.robot.gestures.Gestures`), from the arm base's pose in the cell (``T_cell_base``) and the
goals, and reports per frame: the goal the arm heads for or works at, the hologram's position (the
hover point above it, where the paper shows its goal hologram), and the ghost's planned joint trajectory
over the next ``preview_s`` (joint angles and the tool's position at a few instants), for the headset to
draw the translucent arm that pre-executes each motion. The plan is the arm's commanded motion; a real
controller executes it. It starts at HOME, or, with ``guard``, where the arm was first measured.

With ``guard`` the safety layer (:class:`hair.robot.safety.SafetyLayer`, the workcell's, in the robot
config's mode) guards that real arm: each frame carries the joint state the arm's controller measured
(``arm``: q, dq; a robot bridge adds it to the headset's frames), the layer measures the separation
between the worker the headset tracks and the arm where it is, and its word (stop, resume, a speed scale)
re-plans the intent the controller follows, as in the workcell (:func:`hair.robot.guarding.guard_turn`).
A frame without the arm's state holds a protective stop until one comes: an arm the layer cannot see is
not guarded. No MuJoCo: numpy, Pinocchio and Ruckig only.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from hair.errors import InvalidInputError
from hair.estimation.actions import one_action, pointed_goal
from hair.robot.gestures import Gestures
from hair.robot.goals import arm_goals
from hair.robot.guarding import MeasuredArm, guard_turn, measured_state, safety_word
from hair.robot.kinematics import ArmKinematics
from hair.robot.modes import ArmMode
from hair.robot.planning import JointState, plan_stop
from hair.robot.safety import SafetyLayer
from hair.robot.schedule import ArmSchedule, Hold
from hair.robot.supervisor import RobotConfig, Supervisor
from hair.robot.ur5 import HOME_QPOS
from hair.types import HMD_RATE_HZ, Action, Estimate, Goal, Observation

__all__ = ["RobotIntent"]


class RobotIntent:
    """The supervisor of a live cell's arm and the intent it shows.

    Args:
        goals: The goals (cell frame).
        config: The arm's behaviour (:class:`RobotConfig`).
        T_cell_base: The arm base's pose in the cell (4x4; default identity: the cell is the base's frame).
        seed: The supervisor's random goal order (``yield``, ``ignore``).
        preview_s, samples: How far ahead the ghost's trajectory is reported, at how many instants.
        guard: Guard the real arm with the safety layer (``config.safety``) from each frame's measured arm
            state; ``rate_hz`` (the headset's frame rate, the layer's period) and ``hands`` (those it
            guards, ``right``, ``left``) then apply.
    """

    def __init__(self, goals: list[Goal], config: RobotConfig | None = None, T_cell_base: np.ndarray | None = None,
                 seed: int = 0, preview_s: float = 1.0, samples: int = 6, guard: bool = False,
                 rate_hz: float = HMD_RATE_HZ, hands: tuple[str, ...] = ("right",)) -> None:
        self.config = config or RobotConfig(behaviour="yield")
        self.kinematics = ArmKinematics(T_cell_base)
        points = {g.id: np.asarray(g.position, float) for g in goals}
        self.arm = arm_goals(self.kinematics, points, self.config.hover_m, self.config.goals)
        self.schedule = ArmSchedule(JointState.at_rest(HOME_QPOS))
        self.supervisor = Supervisor(self.config, self.arm.goal_q, self.schedule, np.random.default_rng(seed),
                                     retreat_q=self.arm.retreat_q)
        self.gestures = Gestures(self.supervisor, self.config, {g: p for g, p in points.items() if g in self.arm.goal_q})
        self.preview = np.linspace(0.0, preview_s, samples)
        self.layer = SafetyLayer(self.config.safety, self.config.limits, rate_hz, T_cell_base, hands) if guard else None
        self.real_arm = None if self.layer is None else MeasuredArm(self.layer)
        self._at_arm = False  # whether the plan has been moved to where the real arm was first measured

    @property
    def reads_arm(self) -> bool:
        """Whether the session passes each frame's measured arm state (``guard``)."""
        return self.layer is not None

    def tick(self, estimate: Estimate, actions: Mapping[str, Action], obs: Observation | None = None,
             head_rot: np.ndarray | None = None, arm: Mapping | None = None) -> dict[str, Any]:
        """One frame's estimate and hand actions in (with ``guard``: the frame's ``obs``, ``head_rot`` and
        measured ``arm`` state, ``{"q": ..., "dq": ...}``, for the safety layer; else they are not read);
        the intent to render out (with ``guard``, and the layer's word)."""
        t = estimate.t
        if self.layer is not None and arm is not None and not self._at_arm:
            self._start_at_arm(t, arm)
        action = one_action(dict(actions))
        if action is not None and self.config.stop_gesture:
            self.gestures.gesture(t, action)
        pointed = None if action is None else pointed_goal(action.ray, self.gestures.goal_points)
        self.supervisor.tick(t, estimate, self.gestures.pointing(t, pointed))
        safety = None if self.layer is None else self._guard(t, obs, head_rot, arm)
        sup = self.supervisor
        goal = sup.goal
        plan = [self.schedule.state(t + dt).q for dt in self.preview]
        out = {
            "behaviour": self.config.behaviour, "mode": sup.mode, "stopped": sup.stopped, "goal": goal,
            "hologram": None if goal is None else np.round(self.arm.hover[goal], 4).tolist(),
            "ghost": {"t": np.round(t + self.preview, 4).tolist(), "q": np.round(plan, 4).tolist(),
                      "tool": [np.round(self.kinematics.tool_pose(q).translation, 4).tolist() for q in plan]},
        }
        if safety is not None:
            out["safety"] = safety
        return out

    def _start_at_arm(self, t: float, arm: Mapping) -> None:
        """Move the plan to where the real arm was first measured: a cell's arm need not stand at HOME when
        the session starts, and the plan is what its controller follows (from rest there, or braking first
        if it moves; a move already planned is planned again from there)."""
        self._at_arm = True
        state = measured_state(arm["q"], arm["dq"], t, None)
        if np.max(np.abs(self.schedule.state(t).q - state.q)) <= 1e-6 and np.max(np.abs(state.dq)) <= 1e-6:
            return
        moving = np.max(np.abs(state.dq)) > 1e-3
        self.schedule.schedule(t, plan_stop(state, self.config.limits) if moving else Hold(state))
        sup = self.supervisor
        if sup.mode == ArmMode.MOVING and sup.goal is not None:
            sup.move_to(t, sup.goal, 0.0)

    def _guard(self, t: float, obs: Observation | None, head_rot: np.ndarray | None, arm: Mapping | None) -> dict:
        """The safety layer's turn on the real arm's measured state (a protective stop while it is missing)."""
        sup, layer = self.supervisor, self.layer
        if obs is None or obs.head is None or head_rot is None:
            raise InvalidInputError("a guarded arm needs each frame's head pose")
        state = self.real_arm.read(sup, t, arm)
        if state is None:
            return safety_word(layer, None, True, "missing")
        keypoints = {side: obs.joints(side) for side in layer.hands}
        tick = guard_turn(layer, sup, t, obs.head, head_rot[:, 0], keypoints, measured=state)
        return safety_word(layer, tick, tick.stopped or sup.stopped, "measured")
