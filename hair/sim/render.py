"""Offscreen images of the workcell: the HMD's view and the overview camera.

Headless: ``MUJOCO_GL`` defaults to ``egl`` (set in hair/__init__.py before MuJoCo loads), which renders
on the CPU where no GPU exists. Shadows and reflections are off for speed (they cost ~4x on the CPU).
"""

from __future__ import annotations

import mujoco
import numpy as np

from hair.errors import HairError, InvalidInputError
from hair.sim.workcell import Workcell

__all__ = ["Camera", "RenderError"]


class RenderError(HairError):
    """Offscreen rendering is not available (no EGL/OSMesa context)."""


class Camera:
    """Renders one named camera of a workcell to RGB arrays of shape (height, width, 3)."""

    def __init__(self, cell: Workcell, camera: str = "human/hmd", width: int = 320, height: int = 180) -> None:
        for name, value in (("width", width), ("height", height)):
            if not isinstance(value, int) or not 16 <= value <= 4096:
                raise InvalidInputError(f"image {name} must be an integer in [16, 4096], got {value!r}")
        self.cell = cell
        self.camera = cell.id("camera", camera)
        self.width, self.height = width, height
        self.fovy = float(cell.model.cam_fovy[self.camera])
        try:
            self._renderer = mujoco.Renderer(cell.model, height, width)
        except Exception as exc:  # MuJoCo raises plain errors when no GL context can be made
            raise RenderError(f"cannot render offscreen (MUJOCO_GL={__import__('os').environ.get('MUJOCO_GL')}): {exc}") from exc
        self._opt = mujoco.MjvOption()
        self._opt.geomgroup[:] = [1, 1, 1, 0, 0, 0]  # visuals, ghost and hologram; no collision meshes

    def render(self) -> np.ndarray:
        self._renderer.update_scene(self.cell.data, camera=self.camera, scene_option=self._opt)
        flags = self._renderer.scene.flags
        flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        return self._renderer.render()

    def close(self) -> None:
        self._renderer.close()
