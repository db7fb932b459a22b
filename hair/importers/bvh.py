"""BVH motion capture (the common skeleton format; CMU's library and human-robot-animations ship it) as
:class:`Motion`, read with the maintained ``bvhio`` package.

BVH has no units and is usually y up: ``up`` says the file's up axis, and ``scale`` its unit as a factor
to metres; without one, the unit is read from the size of the skeleton in the file
(:mod:`hair.importers.units`: millimetres for human-robot-animations' files, centimetres for Mixamo's).
Joints are matched by their words where the file spells them otherwise (:mod:`hair.importers.names`:
``right_hand`` finds ``RightHand``). The head joint's world rotation applied to ``forward`` is the HMD's
forward axis: the default, the joint's local -z, is the one that faces the table in
human-robot-animations' files (the hands rest 0.7 m along it; +z points at the wall behind the worker);
hands are joint positions.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hair.errors import TraceFormatError
from hair.importers.motion import Motion, frame_change
from hair.importers.names import hand_names, match_name
from hair.importers.units import SKELETON_REACH_M, unit_for

__all__ = ["read_bvh", "write_bvh"]


def _load(path: Path):
    import bvhio

    try:
        text = path.read_text(errors="strict")
    except (OSError, UnicodeDecodeError) as exc:
        raise TraceFormatError(f"{path}: cannot read a BVH file: {exc}") from exc
    if not text.lstrip().startswith("HIERARCHY"):
        first = text.lstrip().splitlines()[0][:40] if text.strip() else "an empty file"
        raise TraceFormatError(f"{path}: line 1: not a BVH file (expected 'HIERARCHY', got {first!r})")
    if "MOTION" not in text:
        raise TraceFormatError(f"{path}: line {text.count(chr(10)) + 1}: truncated, no MOTION section")
    _check_frames(path, text)
    try:
        return bvhio.readAsBvh(str(path))
    except Exception as exc:  # bvhio raises bare exceptions on malformed files
        raise TraceFormatError(f"{path}: not a valid BVH file: {exc}") from exc


def _check_frames(path: Path, text: str) -> None:
    """Every frame line has the channel count the hierarchy declares, and there are as many as it says."""
    lines = text.splitlines()
    channels = sum(int(line.split()[1]) for line in lines if line.strip().startswith("CHANNELS"))
    m = next((i for i, line in enumerate(lines) if line.strip() == "MOTION"), None)
    try:
        frames = int(lines[m + 1].split(":")[1])
        float(lines[m + 2].split(":")[1])
    except (IndexError, ValueError, TypeError):
        raise TraceFormatError(f"{path}: line {(m or 0) + 2}: expected 'Frames: N' and 'Frame Time: S'") from None
    data = [(n, line) for n, line in enumerate(lines[m + 3:], m + 4) if line.strip()]
    for n, line in data:
        cells = line.split()
        if len(cells) != channels:
            raise TraceFormatError(f"{path}: line {n}: {len(cells)} values, a frame has {channels} (truncated file?)")
        try:
            [float(c) for c in cells]
        except ValueError as exc:
            raise TraceFormatError(f"{path}: line {n}: {exc}") from None
    if len(data) != frames:
        raise TraceFormatError(f"{path}: line {len(lines) + 1}: {len(data)} frames, the header says {frames} "
                               "(truncated file?)")


def read_bvh(path: str | Path, head: str = "head", hands: dict[str, str] | None = None,
             forward: Sequence[float] = (0.0, 0.0, -1.0), up: str = "y", scale: float | None = None) -> Motion:
    """A BVH file as a :class:`Motion` (turned z up, in metres).

    Args:
        head: The joint worn as the HMD ("" for none); hands: hand name to joint (default right_hand and
            left_hand, those the file has); forward: the HMD's forward axis in the head joint's frame; up, scale: the file's
            up axis and the factor to metres (None: read from the person's size).

    Raises:
        TraceFormatError: Not BVH, truncated, a missing joint.
    """
    import bvhio

    path = Path(path)
    container = _load(path)
    root = bvhio.convertBvhToHierarchy(container.Root)
    joints = {entry[0].Name: entry[0] for entry in root.layout()}
    hands = hand_names(hands, joints, "joint", str(path))
    head = match_name(head, joints, "joint", str(path)) if head else head
    n = container.FrameCount
    axis = np.asarray(forward, dtype=float)
    if axis.shape != (3,) or not np.linalg.norm(axis) > 0:
        raise TraceFormatError(f"forward must be three numbers, not all zero, got {forward!r}")
    axis = axis / np.linalg.norm(axis)
    points = {h: np.empty((n, 3)) for h in hands}
    head_p = np.empty((n, 3)) if head else None
    fwd = np.empty((n, 3)) if head else None
    for f in range(n):
        root.loadPose(f)
        for h, name in hands.items():
            points[h][f] = tuple(joints[name].PositionWorld)
        if head:
            head_p[f] = tuple(joints[head].PositionWorld)
            fwd[f] = tuple(joints[head].RotationWorld * _vec(axis))
    t = np.arange(n) * float(container.FrameTime)
    motion = frame_change(Motion(str(path), t, head_p, fwd, points), up=up)
    if scale is not None:
        return frame_change(motion, scale=scale, unit=f"{scale:g} m per unit (given)")
    factor, unit = unit_for(_reach(container.Root), SKELETON_REACH_M, str(path))
    return frame_change(motion, scale=factor, unit=f"{unit} (read from the skeleton's size; --scale to set it)")


def _reach(joint, base: np.ndarray | None = None) -> float:
    """The farthest joint from the root in the rest pose [the file's units]: the sum of OFFSETs down the tree."""
    at = (np.zeros(3) if base is None else base) + np.array(tuple(joint.Offset), dtype=float)
    return max([float(np.linalg.norm(at)), *(_reach(child, at) for child in joint.Children)])


def _vec(a: np.ndarray):
    import glm

    return glm.vec3(*a.tolist())


def write_bvh(path: str | Path, container) -> None:
    """Write a ``bvhio`` container (for tests and for round trips)."""
    import bvhio

    bvhio.writeBvh(str(path), container)
