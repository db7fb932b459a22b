"""The robot's intent for a live headset to render: the supervisor of a real cell's arm planning on the
live estimate, and what it means to do next.

Beside a :class:`hair.live_session.LiveSession`, a :class:`RobotIntent` runs the same supervisor as the
workcell's arm (``yield``, ``assist`` or ``ignore``; the stop gesture and pointing as
:class:`hair.robot.gestures.Gestures`), from the arm base's pose in the cell (``T_cell_base``) and the
goals, and reports per frame: the goal the arm heads for or works at, the hologram's position (the
hover point above it, where the paper shows its goal hologram), and the ghost's planned joint trajectory
over the next ``preview_s`` (joint angles and the tool's position at a few instants), for the headset to
draw the translucent arm that pre-executes each motion. The plan is the arm's commanded motion; a real
controller executes it and reports back its joint state (not read here).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from hair.estimation.actions import one_action
from hair.robot.gestures import Gestures
from hair.robot.goals import arm_goals
from hair.robot.kinematics import ArmKinematics
from hair.robot.planning import JointState
from hair.robot.schedule import ArmSchedule
from hair.robot.supervisor import RobotConfig, Supervisor
from hair.robot.ur5 import HOME_QPOS
from hair.types import Action, Estimate, Goal, Observation

__all__ = ["RobotIntent"]


class RobotIntent:
    """The supervisor of a live cell's arm and the intent it shows.

    Args:
        goals: The goals (cell frame).
        config: The arm's behaviour (:class:`RobotConfig`).
        T_cell_base: The arm base's pose in the cell (4x4; default identity: the cell is the base's frame).
        seed: The supervisor's random goal order (``yield``, ``ignore``).
        preview_s, samples: How far ahead the ghost's trajectory is reported, at how many instants.
    """

    def __init__(self, goals: list[Goal], config: RobotConfig | None = None, T_cell_base: np.ndarray | None = None,
                 seed: int = 0, preview_s: float = 1.0, samples: int = 6) -> None:
        self.config = config or RobotConfig(behaviour="yield")
        self.kinematics = ArmKinematics(T_cell_base)
        points = {g.id: np.asarray(g.position, float) for g in goals}
        self.arm = arm_goals(self.kinematics, points, self.config.hover_m, self.config.goals)
        self.schedule = ArmSchedule(JointState.at_rest(HOME_QPOS))
        self.supervisor = Supervisor(self.config, self.arm.goal_q, self.schedule, np.random.default_rng(seed),
                                     retreat_q=self.arm.retreat_q)
        self.gestures = Gestures(self.supervisor, self.config, {g: p for g, p in points.items() if g in self.arm.goal_q})
        self.preview = np.linspace(0.0, preview_s, samples)

    def tick(self, estimate: Estimate, actions: Mapping[str, Action], obs: Observation | None = None,
             head_rot: np.ndarray | None = None) -> dict[str, Any]:
        """One frame's estimate and hand actions in (``obs`` and ``head_rot``, the frame's, are not read:
        nothing is simulated); the intent to render out."""
        t = estimate.t
        action = one_action(dict(actions))
        if action is not None and self.config.stop_gesture:
            self.gestures.gesture(t, action)
        self.supervisor.tick(t, estimate, self.gestures.pointing(t, action))
        sup = self.supervisor
        goal = sup.goal
        plan = [self.schedule.state(t + dt).q for dt in self.preview]
        return {
            "behaviour": self.config.behaviour, "mode": sup.mode, "stopped": sup.stopped, "goal": goal,
            "hologram": None if goal is None else np.round(self.arm.hover[goal], 4).tolist(),
            "ghost": {"t": np.round(t + self.preview, 4).tolist(), "q": np.round(plan, 4).tolist(),
                      "tool": [np.round(self.kinematics.tool_pose(q).translation, 4).tolist() for q in plan]},
        }
