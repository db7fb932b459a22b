"""Where the arm goes for each goal: a hover pose above its point, tool down, and a retreat pose straight
above that (the quickest way out of a goal's zone), solved once by IK. The workcell's coworker and a live
cell (:mod:`hair.live.intent`) share it."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import NamedTuple

import numpy as np

from hair.errors import UnknownNameError
from hair.robot.kinematics import ArmKinematics, downward_rotation
from hair.robot.ur5 import HOME_QPOS

__all__ = ["RETREAT_M", "ArmGoals", "arm_goals"]

RETREAT_M = 0.20
"""Height of a retreat pose above a goal's hover pose [m]."""


class ArmGoals(NamedTuple):
    """Per goal the arm works at: the hover point [m], its joint angles, and the retreat's."""

    hover: dict[str, np.ndarray]
    goal_q: dict[str, np.ndarray]
    retreat_q: dict[str, np.ndarray]


def arm_goals(kinematics: ArmKinematics, points: Mapping[str, Sequence[float]], hover_m: float,
              work: Sequence[str] | None = None) -> ArmGoals:
    """The hover and retreat poses of ``work`` (default: every goal of ``points``), tool down."""
    base = np.asarray(kinematics.T_world_base.translation, float)
    hover = {name: np.asarray(p, float) + [0.0, 0.0, hover_m] for name, p in points.items()}
    if work is not None:
        unknown = sorted(set(work) - set(hover))
        if unknown:
            raise UnknownNameError(f"robot goals {unknown} are not in the layout; goals: {sorted(hover)}")
        hover = {name: hover[name] for name in work}
    goal_q = {name: kinematics.ik(p, downward_rotation(p - base), q0=HOME_QPOS).q for name, p in hover.items()}
    retreat_q = {name: kinematics.ik(p + [0.0, 0.0, RETREAT_M], downward_rotation(p - base), q0=goal_q[name]).q
                 for name, p in hover.items()}
    return ArmGoals(hover, goal_q, retreat_q)
