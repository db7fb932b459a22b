"""The HMD surveys the workcell before a run: it references the robot and detects the goals.

As in the paper's set-up step, the worker first looks at the arm and at the table; the HMD's depth
sensor gives RGB-D frames of both (in the HMD's own world frame), the arm's model is registered into
the cloud from a rough user guess (:func:`hair.perception.reference`), and the goal objects are found
by their colours (:func:`hair.perception.detect_goals`). The run then uses what the HMD perceived: the
estimator the detected goal points, the arm the referenced base pose and the detected goals, so every
perception error reaches the robot as it would in a real cell.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from hair.errors import HairError
from hair.perception import (
    Detection,
    GoalSpec,
    Referencing,
    detect_goals,
    fuse,
    perturb_pose,
    reference,
)
from hair.perception.cloud import backproject
from hair.perception.referencing import pose_error
from hair.robot.surface import arm_surface
from hair.sim.depth import RGBD, DepthCamera
from hair.sim.layout import PALM_HALF_THICKNESS, Layout
from hair.sim.script import Script
from hair.sim.workcell import Workcell
from hair.types import Goal, check_number

__all__ = ["Survey", "SurveyConfig", "SurveyError", "goal_specs", "survey"]


class SurveyError(HairError):
    """The survey could not reference the robot or find every goal."""


@dataclass(frozen=True)
class SurveyConfig:
    """How the HMD surveys the cell.

    Attributes:
        guess_m, guess_deg: The user's guess of the arm's base pose is off by this much (translation
            [m] in a random direction, rotation [deg] about a random axis).
        depth_noise_m: Gaussian noise of each depth pixel [m].
        depth_dropout: Share of depth pixels with no return.
        width, height: Depth image size [px].
    """

    guess_m: float = 0.05
    guess_deg: float = 5.0
    depth_noise_m: float = 0.003
    depth_dropout: float = 0.0
    width: int = 320
    height: int = 240

    def __post_init__(self) -> None:
        for name in ("guess_m", "guess_deg", "depth_noise_m"):
            check_number(getattr(self, name), f"survey {name}", 0.0)
        check_number(self.depth_dropout, "survey depth_dropout", 0.0, 0.95)


class Survey(NamedTuple):
    """What the HMD perceived, and how far it is from the truth."""

    referencing: Referencing
    T_true: np.ndarray  # the true base pose
    guess: np.ndarray  # the user's guess
    detections: dict[str, Detection]
    goals: list[Goal]  # the estimator's goals, from the detections, in layout order
    frames: list[RGBD]
    cloud: np.ndarray  # the surveyed points in the world [m], (n, 3)
    colours: np.ndarray  # each cloud point's colour, uint8 (n, 3)
    model: np.ndarray  # the arm's surface in its base frame [m], (m, 3)

    @property
    def T_world_base(self) -> np.ndarray:
        """The referenced base pose (what the arm plans with), 4x4."""
        return self.referencing.T_cloud_base

    @property
    def base_error(self) -> tuple[float, float]:
        """Translation [m] and rotation [rad] of the referenced base from the true one."""
        return pose_error(self.T_world_base, self.T_true)

    def goal_errors(self, layout: Layout) -> dict[str, float]:
        """Distance [m] of each detected goal point from the layout's."""
        return {g.id: float(np.linalg.norm(g.position - np.array(layout.object(g.id).grasp_point))) for g in self.goals}

    def summary(self, layout: Layout) -> dict[str, Any]:
        """The figures a run's summary.json holds under ``survey``."""
        dt, dr = self.base_error
        gt, gr = pose_error(self.guess, self.T_true)
        r = self.referencing
        errors = self.goal_errors(layout)
        return {
            "base_error_m": dt, "base_error_deg": math.degrees(dr),
            "guess_error_m": gt, "guess_error_deg": math.degrees(gr),
            "fitness": r.fitness, "rmse_m": r.rmse_m, "inliers": r.inliers, "iterations": r.iterations,
            "goal_error_m": errors, "max_goal_error_m": max(errors.values(), default=0.0),
        }


def goal_specs(layout: Layout) -> list[GoalSpec]:
    """What the detector knows of each goal object of a layout: colour, horizontal radius, grasp height."""
    specs = []
    for o in layout.objects:
        radius = max(o.size[0], o.size[1]) if o.shape in ("box", "ellipsoid") else o.size[0]
        half_height = o.grasp_point[2] - o.position[2] - PALM_HALF_THICKNESS
        specs.append(GoalSpec(o.name, tuple(o.rgba[:3]), float(radius), float(half_height), PALM_HALF_THICKNESS))
    return specs


def _look(cell: Workcell, point) -> None:
    motion = Script(cell.layout).look_at(point).build()
    cell.pose_human(motion.state(motion.duration), forward=True)


def survey(cell: Workcell, config: SurveyConfig, rng: np.random.Generator, q=None) -> Survey:
    """Survey ``cell`` (the arm at joint angles ``q``, by default where it stands): look at the arm,
    then at the goals, reference the arm, detect the goals. The worker is left looking at the goals.

    Raises:
        SurveyError: The referencing failed, or a goal of the layout was not seen.
    """
    q = cell.arm_state()[0] if q is None else np.asarray(q, float)
    T_true = np.eye(4)
    T_true[:3, :3], T_true[:3, 3] = cell.mount_rot, cell.mount_pos
    model = arm_surface(q)
    arm_centre = T_true[:3, :3] @ (0.5 * (model.min(axis=0) + model.max(axis=0))) + T_true[:3, 3]
    goals_centre = np.mean([o.position for o in cell.layout.objects], axis=0)
    camera = DepthCamera(cell, width=config.width, height=config.height)
    frames = []
    try:
        for point in (arm_centre, goals_centre):
            _look(cell, point)
            frames.append(camera.capture(config.depth_noise_m, rng, config.depth_dropout))
    finally:
        camera.close()
    points, colours = [], []
    for f in frames:
        pts, index = backproject(f.depth, f.intrinsics, f.T_world_camera)
        points.append(pts)
        colours.append(f.rgb.reshape(-1, 3)[index])
    cloud = np.concatenate(points)
    guess = perturb_pose(T_true, config.guess_m, config.guess_deg, rng)
    try:
        # A point fits within 1 cm, or within 2.5 sigma of a noisier sensor.
        result = reference(cloud, model, guess, margin=max(0.12, config.guess_m + 0.08),
                           inlier_m=max(0.01, 2.5 * config.depth_noise_m))
    except HairError as exc:
        raise SurveyError(f"the HMD could not reference the robot: {exc}") from exc
    specs = goal_specs(cell.layout)
    detections = fuse([detect_goals(f.rgb, f.depth, f.intrinsics, f.T_world_camera, specs) for f in frames])
    missing = [s.id for s in specs if s.id not in detections]
    if missing:
        raise SurveyError(f"the HMD did not see goal(s) {missing}; seen: {sorted(detections)}")
    goals = [detections[s.id].goal for s in specs]
    return Survey(result, T_true, guess, detections, goals, frames, cloud, np.concatenate(colours), model)
