"""The simulated worker's own arms: shoulder, elbow and wrist posed from the rig's torso, not from the
safety layer's body model.

The layer infers each forearm from what an HMD measures (the shoulder at an offset from the HMD, the
elbow of a two-link arm bent down and out, :mod:`hair.robot.worker`). If the simulator posed its worker
with the same model, the judge would check the layer against its own assumptions. Here the shoulder
sits on the torso (the rig's shoulders, turned with the body, not with the head), and the elbow of each
worker swivels out from straight down by an angle of its own (drawn per run: people hold their elbows
differently), so a head turned away from the body, a lean, or an elbow held high puts the true arm where
the layer's model does not: the judge sees it (:class:`hair.robot.judge.SafetyJudge`'s ``arms``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from hair.errors import InvalidInputError
from hair.robot.worker import two_link_elbow

__all__ = ["SHOULDER_IN_BODY", "SWIVEL_DEG", "ArmPose", "RigArms"]

SHOULDER_IN_BODY = (-0.05, 0.19, 1.36)
"""The left shoulder joint in the body's frame [m] (x forward, y left, z up from the floor): the end of
the rig's shoulders capsule (:mod:`hair.sim.human`); the right one mirrored."""
SWIVEL_DEG = (10.0, 50.0)
"""The range the elbow's swivel out from straight down is drawn from [deg] (the layer's model holds it
at 27, :func:`hair.robot.worker.elbow`)."""


class ArmPose(NamedTuple):
    """One arm's joints [m]."""

    shoulder: np.ndarray
    elbow: np.ndarray
    wrist: np.ndarray


class RigArms:
    """The worker's two arms for one run: ``swivel_deg`` the elbow's swivel out from straight down."""

    def __init__(self, swivel_deg: float = 30.0) -> None:
        if isinstance(swivel_deg, bool) or not (isinstance(swivel_deg, (int, float)) and 0.0 <= swivel_deg <= 90.0):
            raise InvalidInputError(f"elbow swivel must lie in [0, 90] degrees, got {swivel_deg!r}")
        self.swivel = math.radians(swivel_deg)

    @classmethod
    def drawn(cls, rng: np.random.Generator) -> RigArms:
        """A worker's arms drawn from :data:`SWIVEL_DEG`."""
        return cls(float(rng.uniform(*SWIVEL_DEG)))

    def pose(self, body_pos: np.ndarray, body_yaw: float, wrist: np.ndarray, side: str) -> ArmPose:
        """The ``side`` arm reaching ``wrist`` [m] from the shoulder on the torso at ``body_pos`` turned
        by ``body_yaw``: a two-link arm (upper arm, forearm) whose elbow swivels out by the worker's angle;
        straight at full stretch when the wrist lies beyond the arm's reach."""
        c, s = math.cos(body_yaw), math.sin(body_yaw)
        sign = 1.0 if side == "left" else -1.0
        x, y, z = SHOULDER_IN_BODY
        shoulder = np.asarray(body_pos, float) + [c * x - s * sign * y, s * x + c * sign * y, z]
        wrist = np.asarray(wrist, float)
        out = np.array([-s * sign, c * sign, 0.0])  # the body's outward side
        swing = math.sin(self.swivel) * out - math.cos(self.swivel) * np.array([0.0, 0.0, 1.0])
        return ArmPose(shoulder, two_link_elbow(shoulder, wrist, swing), wrist)
