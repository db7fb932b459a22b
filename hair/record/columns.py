"""Column batches and conversions the recorders share: line strips in one vectorised step, hand
joints as keypoints and bones, quaternion order, the goals' colours."""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import rerun as rr

from hair.human.hand import BONES

_BONE_INDEX = np.array(BONES)  # (bones, 2) keypoint indices


_UNKNOWN_RGB, _IRRATIONAL_RGB = (120, 120, 120), (30, 30, 30)


# -- recorded traces -------------------------------------------------------------------------------
_PALETTE = ((46, 160, 44), (214, 39, 40), (31, 119, 180), (255, 127, 14), (148, 103, 189), (140, 86, 75),
            (227, 119, 194), (188, 189, 34), (23, 190, 207))
"""Goal colours of a trace recording (a trace's goals have no colours of their own)."""


def xyzw_from_wxyz(q: np.ndarray) -> np.ndarray:
    """MuJoCo (w, x, y, z) -> Rerun (x, y, z, w); works on shape (4,) and (n, 4)."""
    q = np.asarray(q, float)
    return np.concatenate([q[..., 1:], q[..., :1]], axis=-1)


def wxyz_from_xyzw(q: np.ndarray) -> np.ndarray:
    """Rerun (x, y, z, w) -> MuJoCo (w, x, y, z)."""
    q = np.asarray(q, float)
    return np.concatenate([q[..., 3:], q[..., :3]], axis=-1)


_STRIP_TYPE = rr.components.LineStrip3DBatch([[[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]]).as_arrow_array().type
"""The Arrow type of a batch of 3-D line strips, as rerun-sdk builds it."""


def _strips(strips: np.ndarray) -> pa.Array:
    """Line strips of equal length, shape (n, k, 3), as the Arrow array rerun-sdk would build from them,
    in one vectorised step (the SDK's own conversion loops over the strips in Python, which was the
    largest part of a flush: a hand's 20 bones per sample)."""
    n, k = strips.shape[:2]
    flat = pa.array(np.ascontiguousarray(strips, dtype=np.float32).reshape(-1))
    points = pa.FixedSizeListArray.from_arrays(flat, type=_STRIP_TYPE.value_type)
    return pa.ListArray.from_arrays(pa.array(np.arange(n + 1, dtype=np.int32) * k), points, type=_STRIP_TYPE)


def _hand_columns(entity: str, joints: list) -> list[tuple[str, object]]:
    """Column batches of a hand's keypoints and bones, one row per sample (none while ``joints[k]`` is
    None, i.e. the hand is not tracked): [(entity/keypoints, ...), (entity/bones, ...)]."""
    seen = [j is not None for j in joints]
    flat = np.concatenate([j for j in joints if j is not None]) if any(seen) else np.zeros((0, 3))
    bones = flat.reshape(-1, 21, 3)[:, _BONE_INDEX].reshape(-1, 2, 3)  # (tracked * bones, 2, 3)
    return [(f"{entity}/keypoints", rr.Points3D.columns(positions=flat).partition([21 if s else 0 for s in seen])),
            (f"{entity}/bones", rr.LineStrips3D.columns(strips=_strips(bones)).partition([len(BONES) if s else 0 for s in seen]))]
