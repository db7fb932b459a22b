"""Goal detection from an RGB-D frame: the goal objects found by their known colours, placed in 3-D.

A stand-in for a learned detector with the same output: per known object, where it is in the world.
Pixels whose chromaticity (colour with brightness divided out, so shading matters little) lies near the
object's are its mask; their 3-D points, trimmed to one object's extent around their median, are its
visible surface (each pixel's depth averaged with its neighbours on the object first, so sensor noise
does not lift the top). Objects stand on a table and the HMD looks down on them, so the top of that
surface is seen whole: the goal point (where a palm rests on the object) is the centre of the top band,
raised by the grasp offset.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from hair.errors import InvalidInputError
from hair.perception.cloud import backproject, check_pose, valid_depth
from hair.types import Goal, Intrinsics, check_number

__all__ = ["Detection", "GoalSpec", "detect_goals", "fuse"]

TOP_BAND_M = 0.01
"""The top band of an object's visible surface [m]: its points' centre is the top's centre."""
SMOOTH_PX = 2
"""Each goal pixel's depth is the mean over its 5 x 5 window of goal pixels (sensor noise / ~5)."""


class GoalSpec(NamedTuple):
    """What the detector knows of a goal object: its id, colour (RGB in [0, 1]), horizontal radius [m],
    half height (centre to top) [m], and the grasp point's height above the top [m]."""

    id: str
    rgb: tuple[float, float, float]
    radius: float
    half_height: float
    grasp_offset: float = 0.012


class Detection(NamedTuple):
    """One detected goal: its centre in the world [m], the pixels that voted and the goal point."""

    id: str
    position: np.ndarray
    pixels: int
    goal: Goal


def _box_sum(a: np.ndarray, r: int) -> np.ndarray:
    """Sum of ``a`` over the (2r + 1)^2 window around each pixel (zero outside), by an integral image."""
    c = np.pad(a, ((r + 1, r), (r + 1, r))).cumsum(axis=0).cumsum(axis=1)
    n = 2 * r + 1
    return c[n:, n:] - c[:-n, n:] - c[n:, :-n] + c[:-n, :-n]


def _masked_mean(depth: np.ndarray, mask: np.ndarray, r: int) -> np.ndarray:
    """The depth averaged over each mask pixel's window, among mask pixels only (0 off the mask): an
    object's own depth noise averages out without mixing in what lies behind its edges."""
    m = mask.astype(float)
    total, count = _box_sum(np.where(mask, depth, 0.0), r), _box_sum(m, r)
    return np.where(mask, total / np.maximum(count, 1.0), 0.0)


def _chroma(rgb: np.ndarray) -> np.ndarray:
    total = rgb.sum(axis=-1, keepdims=True)
    return rgb / np.maximum(total, 1e-6)


def _check_spec(spec: GoalSpec) -> None:
    if not isinstance(spec, GoalSpec):
        raise InvalidInputError(f"specs must be GoalSpec values, got {spec!r}")
    rgb = np.asarray(spec.rgb, float)
    if rgb.shape != (3,) or not ((rgb >= 0) & (rgb <= 1)).all() or rgb.sum() <= 0:
        raise InvalidInputError(f"goal {spec.id!r}: rgb must be 3 values in [0, 1], not all 0, got {spec.rgb!r}")
    check_number(spec.radius, f"goal {spec.id!r}: radius", 0.0, low_open=True)
    check_number(spec.half_height, f"goal {spec.id!r}: half_height", 0.0)
    check_number(spec.grasp_offset, f"goal {spec.id!r}: grasp_offset", 0.0)


def detect_goals(rgb, depth, intrinsics: Intrinsics, T_world_camera, specs: Sequence[GoalSpec],
                 tolerance: float = 0.05, min_pixels: int = 12, max_depth: float = 4.0) -> dict[str, Detection]:
    """The goals of ``specs`` visible in one RGB-D frame.

    Args:
        rgb: Colour image, uint8 (h, w, 3).
        depth: Depth along the optical axis [m], (h, w); 0 where nothing is seen.
        intrinsics: The camera's intrinsics (colour and depth registered, as an RGB-D sensor gives them).
        T_world_camera: The camera's pose in the world (OpenCV axes), 4x4.
        specs: The goal objects to look for.
        tolerance: Largest chromaticity distance of a goal's pixel from its colour.
        min_pixels: Fewer matching pixels than this is "not seen".

    Returns:
        Detections by goal id; goals not seen are absent.
    """
    rgb = np.asarray(rgb)
    k = intrinsics
    if rgb.shape != (k.height, k.width, 3):
        raise InvalidInputError(f"rgb must have shape ({k.height}, {k.width}, 3) as its intrinsics, got {rgb.shape}")
    T = check_pose(T_world_camera, "T_world_camera")
    ids = [s.id for s in specs]
    dup = sorted({i for i in ids if ids.count(i) > 1})
    if dup:
        raise InvalidInputError(f"goal ids must be unique, got duplicates {dup}")
    for spec in specs:
        _check_spec(spec)
    check_number(tolerance, "tolerance", 0.0, 1.0, low_open=True)
    d = np.asarray(depth, dtype=float)
    if d.shape != (k.height, k.width):
        raise InvalidInputError(f"depth must have shape ({k.height}, {k.width}) as its intrinsics, got {d.shape}")
    colours = rgb.astype(float) / 255.0
    seen = valid_depth(d, max_depth)
    bright = colours.max(axis=2) > 0.08  # chromaticity of near-black pixels is noise
    chroma = _chroma(colours)
    out: dict[str, Detection] = {}
    for spec in specs:
        target = _chroma(np.asarray(spec.rgb, float))
        mask = seen & bright & (np.linalg.norm(chroma - target, axis=2) < tolerance)
        if mask.sum() < min_pixels:
            continue
        pts, _ = backproject(_masked_mean(d, mask, SMOOTH_PX), k, T, max_depth)
        centre = np.median(pts, axis=0)
        pts = pts[np.linalg.norm(pts - centre, axis=1) < 2.0 * spec.radius + 0.02]
        if len(pts) < min_pixels:
            continue
        top = float(np.percentile(pts[:, 2], 95))
        band = pts[pts[:, 2] > top - TOP_BAND_M]
        x, y = band[:, 0].mean(), band[:, 1].mean()
        position = np.array([x, y, top - spec.half_height])
        goal = Goal(spec.id, (x, y, top + spec.grasp_offset))
        out[spec.id] = Detection(spec.id, position, len(pts), goal)
    return out


def fuse(frames: Sequence[dict[str, Detection]]) -> dict[str, Detection]:
    """Detections of several frames, per goal the pixel-weighted mean position."""
    out: dict[str, Detection] = {}
    for frame in frames:
        for gid, det in frame.items():
            prev = out.get(gid)
            if prev is None:
                out[gid] = det
                continue
            n = prev.pixels + det.pixels
            pos = (prev.position * prev.pixels + det.position * det.pixels) / n
            top = prev.goal.position - prev.position
            out[gid] = Detection(gid, pos, n, Goal(gid, pos + top))
    return out
