"""The HMD's depth sensor: RGB-D frames of the workcell from the head, as a spatial-mapping camera
would give them (holograms, the ghost arm and collision shapes are invisible to it)."""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np

from hair.errors import InvalidInputError
from hair.sim.render import RenderError
from hair.sim.workcell import Workcell
from hair.types import Intrinsics

__all__ = ["RGBD", "DepthCamera"]

_CV_FROM_GL = np.diag([1.0, -1.0, -1.0])
"""MuJoCo cameras look along -z with y up; OpenCV's along +z with y down."""


class RGBD(NamedTuple):
    """One RGB-D frame: colour (h, w, 3) uint8, depth along the optical axis [m] (h, w; 0 where
    nothing is seen), intrinsics, and the camera's pose in the world (OpenCV axes), 4x4."""

    rgb: np.ndarray
    depth: np.ndarray
    intrinsics: Intrinsics
    T_world_camera: np.ndarray


class DepthCamera:
    """Renders RGB-D frames from a camera of the workcell (``human/depth`` by default).

    Args:
        cell: The workcell.
        camera: Camera name.
        width, height: Image size [px].
        max_depth: Depth beyond this [m] reads as nothing seen (a sensor's range).
    """

    def __init__(self, cell: Workcell, camera: str = "human/depth", width: int = 320, height: int = 240,
                 max_depth: float = 3.5) -> None:
        for name, value in (("width", width), ("height", height)):
            if not isinstance(value, int) or not 16 <= value <= 4096:
                raise InvalidInputError(f"image {name} must be an integer in [16, 4096], got {value!r}")
        if not max_depth > 0:
            raise InvalidInputError(f"max_depth must be > 0 m, got {max_depth!r}")
        self.cell = cell
        self.camera = cell.id("camera", camera)
        self.max_depth = float(max_depth)
        self.intrinsics = Intrinsics.from_fovy(width, height, float(cell.model.cam_fovy[self.camera]))
        try:
            self._renderer = mujoco.Renderer(cell.model, height, width)
        except Exception as exc:  # MuJoCo raises plain errors when no GL context can be made
            raise RenderError(f"cannot render offscreen: {exc}") from exc
        self._opt = mujoco.MjvOption()
        self._opt.geomgroup[:] = [1, 0, 1, 0, 0, 0]  # scene and arm visuals; no ghost, hologram or collision

    def pose(self) -> np.ndarray:
        """The camera's pose in the world, OpenCV axes (x right, y down, z forward), 4x4."""
        d = self.cell.data
        T = np.eye(4)
        T[:3, :3] = d.cam_xmat[self.camera].reshape(3, 3) @ _CV_FROM_GL
        T[:3, 3] = d.cam_xpos[self.camera]
        return T

    def capture(self, noise_m: float = 0.0, rng: np.random.Generator | None = None, dropout: float = 0.0) -> RGBD:
        """One frame of the current state. ``noise_m``: Gaussian depth noise per pixel [m]; ``dropout``:
        the share of pixels that return no depth (dark, oblique or specular surfaces); both need ``rng``."""
        if not (noise_m >= 0):
            raise InvalidInputError(f"noise_m must be >= 0, got {noise_m!r}")
        if not (0 <= dropout < 1):
            raise InvalidInputError(f"dropout must be a share in [0, 1), got {dropout!r}")
        if (noise_m > 0 or dropout > 0) and rng is None:
            raise InvalidInputError(f"depth noise needs a seeded rng (noise_m={noise_m}, dropout={dropout}, rng None)")
        mujoco.mj_camlight(self.cell.model, self.cell.data)  # cameras follow the (possibly just posed) head
        r = self._renderer
        r.update_scene(self.cell.data, camera=self.camera, scene_option=self._opt)
        flags = r.scene.flags
        flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        rgb = r.render().copy()
        r.enable_depth_rendering()
        try:
            depth = r.render().astype(float)
        finally:
            r.disable_depth_rendering()
        depth[depth > self.max_depth] = 0.0
        if noise_m > 0:
            seen = depth > 0
            depth[seen] += rng.normal(0.0, noise_m, int(seen.sum()))
        if dropout > 0:
            depth[rng.random(depth.shape) < dropout] = 0.0
        return RGBD(rgb, depth, self.intrinsics, self.pose())

    def close(self) -> None:
        self._renderer.close()
