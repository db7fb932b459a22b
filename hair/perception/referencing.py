"""HMD <-> robot referencing: fit the arm's model into the HMD's point cloud from a rough user guess.

The paper's semi-automatic method (Puljiz et al. 2019, "Referencing between a head-mounted device and
robotic manipulators"): the user places the robot roughly (a hologram dragged onto the real arm), the
HMD's point cloud is filtered to the region around that guess, and a registration refines the guess; the
guess keeps the registration out of local minima. Here the registration is small_gicp's GICP, coarse to
fine, from the cropped cloud (a partial view) into the model (the whole surface), so points the HMD
cannot see do not pull the fit.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import small_gicp

from hair.errors import HairError, InvalidInputError
from hair.perception.cloud import check_points, check_pose
from hair.types import check_number

__all__ = ["Referencing", "ReferencingError", "crop", "drop_support", "perturb_pose", "pose_error", "reference"]

CORR = 2.0
"""Correspondences count up to this many voxels apart at each level of the registration."""
NEIGHBOURS = 20
"""Neighbours of each downsampled point whose spread is its GICP covariance."""
RESOLUTIONS = (0.06, 0.03, 0.015, 0.01)
"""Voxel sizes of the coarse-to-fine registration [m]; correspondences up to 2.5 voxels apart count."""


YAW_STARTS = (0.0, 15.0, -15.0, 30.0, -30.0, 45.0, -45.0)
"""Default starting headings [deg] relative to the guess: a user's heading guess is the least sure
part, and each extra start costs one more registration (tools/bench_perception.py: upright guesses
60 deg off are found 20 times in 20; starts of +-60 deg find no more)."""
MAX_TURN_DEG = 90.0
"""A fit turned further than this from the guess is refused: at home the arm is nearly symmetric about
its vertical axis, and a fit turned by 180 degrees once fitted 94% of the points near it."""


class Referencing(NamedTuple):
    """A referencing result: the robot base's pose in the cloud's frame and how well the model fits."""

    T_cloud_base: np.ndarray  # 4x4: a point in the base frame -> the same point in the cloud's frame
    fitness: float  # of the cloud points within 3 inlier_m of the fitted model, the share within inlier_m
    rmse_m: float  # RMS distance of the inliers to the model [m]
    inliers: int  # cloud points within inlier_m of the fitted model
    points: int  # cloud points kept by the crop
    iterations: int  # GICP iterations over all levels
    converged: bool  # GICP converged on the finest level
    correction_m: float  # how far the result moved the guess: translation [m] ...
    correction_rad: float  # ... and rotation [rad]


class ReferencingError(HairError):
    """The model does not fit the cloud well enough; ``result`` holds the attempt's figures."""

    def __init__(self, message: str, result: Referencing | None = None) -> None:
        super().__init__(message)
        self.result = result


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix of ``angle`` [rad] about the unit ``axis`` (Rodrigues)."""
    x, y, z = axis
    K = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)


def _unit(rng: np.random.Generator) -> np.ndarray:
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def perturb_pose(T, translation_m: float, rotation_deg: float, rng: np.random.Generator,
                 upright: bool = False) -> np.ndarray:
    """``T`` moved by exactly ``translation_m`` in a random direction and turned by exactly
    ``rotation_deg`` about a random axis through its own origin (about its vertical axis, by a random
    sign, with ``upright``: a hologram placed in a gravity-aligned HMD frame stays upright): a user's
    rough guess of a pose."""
    T = check_pose(T, "T")
    check_number(translation_m, "translation_m", 0.0)
    check_number(rotation_deg, "rotation_deg", 0.0)
    out = T.copy()
    axis = np.array([0.0, 0.0, rng.choice([-1.0, 1.0])]) if upright else _unit(rng)
    out[:3, :3] = T[:3, :3] @ _rotation(axis, math.radians(rotation_deg))
    out[:3, 3] = T[:3, 3] + translation_m * _unit(rng)
    return out


def pose_error(T_a, T_b) -> tuple[float, float]:
    """Translation [m] and rotation angle [rad] between two poses."""
    A, B = check_pose(T_a, "T_a"), check_pose(T_b, "T_b")
    dR = A[:3, :3].T @ B[:3, :3]
    angle = math.acos(max(-1.0, min(1.0, (np.trace(dR) - 1.0) / 2.0)))
    return float(np.linalg.norm(A[:3, 3] - B[:3, 3])), angle


def _invert(T: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = T[:3, :3].T
    out[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return out


def crop(cloud: np.ndarray, model_in_cloud: np.ndarray, margin: float) -> np.ndarray:
    """The cloud points within ``margin`` of the guessed model's surface (its points voxelised to
    ``margin``), the paper's filtering step: table, floor and worker drop out."""
    grid = small_gicp.voxelgrid_sampling(model_in_cloud, margin / 2.0)
    tree = small_gicp.KdTree(grid.points())
    _, sq = tree.batch_nearest_neighbor_search(cloud)
    return cloud[np.asarray(sq) <= margin * margin]


def drop_support(points: np.ndarray, height: float, search: float, clearance: float = 0.012) -> np.ndarray:
    """``points`` without the horizontal surface the arm stands on (and anything below it).

    The HMD's frame is gravity-aligned (z up), so the support is the layer of heights (+-3 cm) around
    the densest 5 mm within ``search`` of the guessed base ``height``; points up to ``clearance``, or
    three times the layer's own spread (a noisier sensor's), above its median go. With no such layer
    (under a tenth of the points), nothing is dropped. A table left in pulls the coarse registration
    levels off the arm."""
    z = points[:, 2]
    near = z[np.abs(z - height) < search]
    if near.size == 0 or near.size < 0.1 * len(points):
        return points
    counts, edges = np.histogram(near, bins=max(1, int(2 * search / 0.005)))
    k = int(counts.argmax())
    peak = 0.5 * (edges[k] + edges[k + 1])
    layer = near[np.abs(near - peak) < 0.03]
    if layer.size < 0.1 * len(points):
        return points
    level = float(np.median(layer))
    spread = 1.4826 * float(np.median(np.abs(layer - level)))  # robust sigma of the surface's depth noise
    return points[z > level + max(clearance, 3.0 * spread)]


def _check_inputs(cloud, model, guess, margin, resolutions, inlier_m, min_fitness, max_iterations, yaw_starts,
                  max_turn_deg) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`reference`'s arguments checked (each error names the argument and the value)."""
    cloud = check_points(cloud, "cloud")
    model = check_points(model, "model")
    guess = check_pose(guess, "guess")
    check_number(margin, "margin", 0.0, low_open=True)
    check_number(inlier_m, "inlier_m", 0.0, low_open=True)
    check_number(min_fitness, "min_fitness", 0.0, 1.0)
    check_number(max_turn_deg, "max_turn_deg", 0.0, 180.0, low_open=True)
    if not resolutions:
        raise InvalidInputError("resolutions must be at least one voxel size, got none")
    for r in resolutions:
        check_number(r, "each of resolutions", 0.0, low_open=True)
    if not (isinstance(max_iterations, int) and max_iterations > 0):
        raise InvalidInputError(f"max_iterations must be a positive integer, got {max_iterations!r}")
    if not yaw_starts:
        raise InvalidInputError("yaw_starts must be at least one heading in degrees, got none")
    for y in yaw_starts:
        check_number(y, "each of yaw_starts")
    if len(model) < 10:
        raise InvalidInputError(f"model needs at least 10 points, got {len(model)}")
    return cloud, model, guess


def reference(cloud, model, guess, margin: float = 0.12, resolutions: Sequence[float] = RESOLUTIONS,
              inlier_m: float = 0.01, min_fitness: float = 0.9, max_iterations: int = 30,
              yaw_starts: Sequence[float] = YAW_STARTS, support: bool = True, max_turn_deg: float = MAX_TURN_DEG
              ) -> Referencing:
    """Refine a guess of the robot base's pose in the cloud's frame by registering the model into it.

    Args:
        cloud: The HMD's points in its own (anchor) frame [m]. Shape (n, 3).
        model: Points on the arm's surface in its base frame, at its current joint angles (see
            :func:`hair.robot.surface.arm_surface`). Shape (m, 3).
        guess: The user's guess of the base pose in the cloud's frame, 4x4.
        margin: Crop radius around the guessed model [m]; it must cover the guess's error.
        resolutions: Voxel sizes, coarse to fine [m].
        inlier_m: A cloud point within this distance of the model counts as fitting [m].
        min_fitness: Below this :attr:`Referencing.fitness` the referencing fails: a right fit puts nearly
            every point close to the model within ``inlier_m`` of it (1.00 in the workcell with 3 mm depth
            noise), a fit stuck beside the arm 0.5-0.8 of them.
        max_iterations: GICP iterations per level.
        yaw_starts: Headings [deg] about the guessed base's vertical axis to start a registration from;
            a fit that passes ``min_fitness`` with the most inliers wins (``(0,)``: the guess alone).
        support: Drop the horizontal surface the arm stands on from the cloud first
            (:func:`drop_support`; the cloud's z axis must point up, as an HMD's world frame does).
        max_turn_deg: A fit turned by more than this from the guess fails however well it fits: the arm
            is nearly symmetric about its vertical axis, so a fit turned by 180 degrees can fit the cloud
            almost as well as the right one, and only the guess tells them apart.

    Raises:
        ReferencingError: Too few points near the guess, the fit below ``min_fitness``, or turned by more
            than ``max_turn_deg`` from the guess.
    """
    cloud, model, guess = _check_inputs(cloud, model, guess, margin, resolutions, inlier_m, min_fitness,
                                        max_iterations, yaw_starts, max_turn_deg)
    near = crop(cloud, model @ guess[:3, :3].T + guess[:3, 3], margin)
    if support:
        near = drop_support(near, float(guess[2, 3]), margin)
    if len(near) < 50:
        raise ReferencingError(f"only {len(near)} cloud points lie within margin={margin} m of the guessed robot "
                               f"(of {len(cloud)}); is the arm in view, and the guess within {margin} m of it?")
    tree = small_gicp.KdTree(model)
    # Each level's clouds are downsampled, with their covariances and the model's tree, once for all starts.
    levels = [(float(r), *small_gicp.preprocess_points(model, float(r), NEIGHBOURS),
               small_gicp.preprocess_points(near, float(r), NEIGHBOURS)[0]) for r in resolutions]
    best: Referencing | None = None
    max_turn = math.radians(max_turn_deg)
    for start in _starts(guess, yaw_starts):
        attempt = _register(near, model, tree, start, levels, max_iterations, inlier_m, guess)
        if best is None or _rank(attempt, min_fitness, max_turn) > _rank(best, min_fitness, max_turn):
            best = attempt
    if best.correction_rad > max_turn:
        raise ReferencingError(f"referencing failed: the fit turned the guess by {math.degrees(best.correction_rad):.0f} "
                               f"deg (max_turn_deg={max_turn_deg}); the arm is nearly symmetric about its "
                               "vertical axis, so guess its heading closer", best)
    if best.fitness < min_fitness:
        raise ReferencingError(f"referencing failed: fitness {best.fitness:.2f} ({best.inliers} of the cloud points "
                               f"near the fitted arm within inlier_m={inlier_m} m) (min_fitness={min_fitness}); "
                               "the guess may be too far off", best)
    return best


def _rank(fit: Referencing, min_fitness: float, max_turn: float) -> tuple:
    """Fits within ``max_turn`` [rad] of the guess first, then those that pass ``min_fitness``, then the
    one explaining the most points."""
    return (fit.correction_rad <= max_turn, fit.fitness >= min_fitness, fit.inliers, -fit.rmse_m)


def _starts(guess: np.ndarray, yaw_starts: Sequence[float]) -> list[np.ndarray]:
    """The guess turned about its own vertical (z) axis by each of ``yaw_starts`` [deg]: a user's guess
    is least sure of the heading, and each start is a separate registration."""
    out = []
    for yaw in yaw_starts:
        T = guess.copy()
        T[:3, :3] = guess[:3, :3] @ _rotation(np.array([0.0, 0.0, 1.0]), math.radians(yaw))
        out.append(T)
    return out


def _register(near: np.ndarray, model: np.ndarray, tree, start: np.ndarray, levels: Sequence[tuple],
              max_iterations: int, inlier_m: float, guess: np.ndarray) -> Referencing:
    """One coarse-to-fine GICP from ``start`` over the preprocessed ``levels`` (voxel size, model cloud,
    model tree, cropped cloud), scored against the full ``model`` (its ``tree``)."""
    T_base_cloud = _invert(start)
    iterations, converged = 0, False
    for res, model_pc, model_tree, near_pc in levels:
        result = small_gicp.align(model_pc, near_pc, model_tree, init_T_target_source=T_base_cloud,
                                  registration_type="GICP", max_correspondence_distance=CORR * res,
                                  max_iterations=max_iterations, num_threads=1)
        T_base_cloud = np.asarray(result.T_target_source)
        iterations += int(result.iterations)
        converged = bool(result.converged)
    fitted = near @ T_base_cloud[:3, :3].T + T_base_cloud[:3, 3]
    _, sq = tree.batch_nearest_neighbor_search(fitted)
    sq = np.asarray(sq)
    inliers = sq <= inlier_m * inlier_m
    nearby = int((sq <= (3.0 * inlier_m) ** 2).sum())
    fitness = float(inliers.sum() / nearby) if nearby else 0.0
    rmse = float(math.sqrt(sq[inliers].mean())) if inliers.any() else math.inf
    T = _invert(T_base_cloud)
    dt, dr = pose_error(guess, T)
    return Referencing(T, fitness, rmse, int(inliers.sum()), len(near), iterations, converged, dt, dr)
