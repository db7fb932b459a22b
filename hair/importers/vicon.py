"""Vicon Nexus CSV exports ("Objects" / global segment angles and translations) as :class:`Motion`.

The layout (shared/data/human-robot-animations): line 1 ``Objects``, line 2 the frame rate, line 3 the
segment names (``Global Angle head:head``, ...), line 4 ``Frame, Sub Frame`` then ``RX RY RZ TX TY TZ``
per segment, line 5 the units (rad, mm); one row per frame, empty cells where a marker was lost.

Neither the rotation convention nor how the head segment's axes sit on the face is documented; both were
measured from the data (:func:`fit_head_axes`, ``python tools/measure_vicon_head.py``; docs/real_motion.md):
of nine conventions, extrinsic x-y-z angles (R = Rz(RZ) Ry(RY) Rx(RX)) point one fixed head axis most
consistently at where the hands come to rest in front of the body (median 24 degrees over 670 rests of 29
recordings; the next best 26 to 30), and that axis is (0.15, 0.76, -0.64) in the head frame: the
segment's +y axis pitched 40 degrees down, the way a worker looks at a table with head and eyes. It is
the default forward axis; ``forward`` takes another (e.g. (0, 1, 0), the segment's level +y).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hair.errors import TraceFormatError
from hair.importers.motion import Motion
from hair.importers.names import hand_names, match_name

__all__ = ["CONVENTION", "FORWARD", "fit_head_axes", "read_vicon", "rotations"]

CONVENTION = "xyz"
"""scipy's name of the measured convention: extrinsic rotations about x, then y, then z."""
FORWARD = (0.15, 0.76, -0.64)
"""The head frame's forward axis, measured (:func:`fit_head_axes` over the 29 recordings)."""
_UNITS = {"mm": 0.001, "cm": 0.01, "m": 1.0}


def _table(path: Path) -> tuple[float, list[str], list[str], np.ndarray]:
    """Rate, segment names, units and the numbers (NaN for empty cells) of a Vicon export."""
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise TraceFormatError(f"{path}: cannot read a Vicon CSV export: {exc}") from exc
    lines = text.splitlines()
    if not lines or lines[0].strip().strip(",") != "Objects":
        first = lines[0][:40] if lines else "an empty file"
        raise TraceFormatError(f"{path}: line 1: not a Vicon 'Objects' export (expected 'Objects', got {first!r})")
    if len(lines) < 6:
        raise TraceFormatError(f"{path}: line {len(lines) + 1}: truncated, the header needs 5 lines and one frame")
    try:
        rate = float(lines[1].strip().strip(","))
    except ValueError:
        raise TraceFormatError(f"{path}: line 2: frame rate must be a number, got {lines[1][:20]!r}") from None
    if not rate > 0:
        raise TraceFormatError(f"{path}: line 2: frame rate must be positive, got {rate}")
    segments = [c.split(":")[-1].strip() for c in lines[2].split(",") if c.strip()]
    columns = lines[3].split(",")
    units = lines[4].split(",")
    width = 2 + 6 * len(segments)
    if len(columns) < width or [c.strip() for c in columns[2:8]] != ["RX", "RY", "RZ", "TX", "TY", "TZ"]:
        raise TraceFormatError(f"{path}: line 4: expected Frame, Sub Frame, then RX RY RZ TX TY TZ for each of "
                               f"{len(segments)} segments, got {lines[3][:60]!r}")
    rows = []
    for n, line in enumerate(lines[5:], 6):
        if not line.strip():
            continue
        cells = line.split(",")
        if len(cells) < width:
            raise TraceFormatError(f"{path}: line {n}: {len(cells)} cells, a frame has {width} (truncated file?)")
        try:
            rows.append([float(c) if c.strip() else np.nan for c in cells[:width]])
        except ValueError as exc:
            raise TraceFormatError(f"{path}: line {n}: {exc}") from None
    if len(rows) < 2:
        raise TraceFormatError(f"{path}: line {len(lines) + 1}: fewer than two frames")
    return rate, segments, [u.strip() for u in units], np.array(rows)


def _segment(path: Path, segments: list[str], units: list[str], data: np.ndarray, name: str
             ) -> tuple[np.ndarray, np.ndarray]:
    """The angles [rad] and the position [m] of one segment (matched by its words, as a BVH joint)."""
    name = match_name(name, segments, "segment", str(path))
    k = 2 + 6 * segments.index(name)
    unit = units[k + 3] if len(units) > k + 3 else "mm"
    if unit not in _UNITS:
        raise TraceFormatError(f"{path}: line 5: unit of {name} TX must be one of {sorted(_UNITS)}, got {unit!r}")
    return data[:, k:k + 3], data[:, k + 3:k + 6] * _UNITS[unit]


def rotations(angles: np.ndarray, convention: str = CONVENTION) -> np.ndarray:
    """Rotation matrices, shape (n, 3, 3), of Vicon global angles (n, 3) [rad]; NaN rows stay NaN."""
    from scipy.spatial.transform import Rotation

    out = np.full((angles.shape[0], 3, 3), np.nan)
    ok = np.isfinite(angles).all(axis=1)
    if ok.any():
        out[ok] = Rotation.from_euler(convention, angles[ok]).as_matrix()
    return out


def read_vicon(path: str | Path, head: str = "head", hands: dict[str, str] | None = None,
               forward: Sequence[float] = FORWARD, convention: str = CONVENTION) -> Motion:
    """A Vicon export as a :class:`Motion` (metres; the Vicon room frame, which is z up).

    Args:
        path: The CSV file.
        head: The segment worn as the HMD ("" for none).
        hands: Hand name ("right", "left") to segment; default ``right_hand`` and ``left_hand``, those the
            file has.
        forward: The HMD's forward axis in the head segment's frame.
        convention: The angles' convention (scipy's Euler sequence name).

    Raises:
        TraceFormatError: Not a Vicon export, a missing segment, a truncated or garbled row (one line
            naming the file and the line).
    """
    path = Path(path)
    rate, segments, units, data = _table(path)
    frames = data[:, 0]
    if np.isnan(frames).any():
        bad = int(np.flatnonzero(np.isnan(frames))[0]) + 6
        raise TraceFormatError(f"{path}: line {bad}: the Frame cell is empty")
    t = (frames - frames[0]) / rate
    if not np.all(np.diff(t) > 0):
        bad = int(np.flatnonzero(np.diff(t) <= 0)[0]) + 7
        raise TraceFormatError(f"{path}: line {bad}: frame numbers must increase")
    hands = hand_names(hands, segments, "segment", str(path))
    points = {h: _segment(path, segments, units, data, seg)[1] for h, seg in hands.items()}
    head_p = fwd = None
    if head:
        angles, head_p = _segment(path, segments, units, data, head)
        axis = np.asarray(forward, dtype=float)
        if axis.shape != (3,) or not np.linalg.norm(axis) > 0:
            raise TraceFormatError(f"forward must be three numbers, not all zero, got {forward!r}")
        fwd = rotations(angles, convention) @ (axis / np.linalg.norm(axis))
    return Motion(str(path), t, head_p, fwd, points, "the file's own (line 5)")


def fit_head_axes(paths: Sequence[str | Path], conventions: Sequence[str] = ("xyz", "XYZ", "zyx", "ZYX", "yxz", "YXZ",
                                                                              "zxy", "ZXY", "xzy")
                  ) -> list[dict]:
    """How consistently each rotation convention points one head axis at the hands' rests.

    A rest is a frame where a hand moves slower than 5 cm/s, lies 20 cm or more below the head and 35 cm
    or more (horizontally) from the hip, i.e. out on the table (every 10th such frame). Per convention,
    the head-frame axis that best points at those rests is the normalised mean of the rest directions in
    the head frame; reported with the median and quartiles of the angle to them [deg], best first.
    """
    dirs, angles = [], []
    for path in paths:
        path = Path(path)
        rate, segments, units, data = _table(path)
        rot, head = _segment(path, segments, units, data, "head")
        hip = _segment(path, segments, units, data, "hip")[1]
        for hand in ("right_hand", "left_hand"):
            p = _segment(path, segments, units, data, hand)[1]
            speed = np.linalg.norm(np.diff(p, axis=0), axis=1) * rate
            rest = np.flatnonzero(speed < 0.05)
            rest = rest[(p[rest, 2] < head[rest, 2] - 0.2)
                        & (np.linalg.norm((p[rest] - hip[rest])[:, :2], axis=1) > 0.35)][::10]
            rest = rest[np.isfinite(rot[rest]).all(1) & np.isfinite(p[rest]).all(1) & np.isfinite(head[rest]).all(1)]
            d = p[rest] - head[rest]
            dirs.append(d / np.linalg.norm(d, axis=1, keepdims=True))
            angles.append(rot[rest])
    d, a = np.concatenate(dirs), np.concatenate(angles)
    out = []
    for conv in conventions:
        m = rotations(a, conv)
        local = np.einsum("nji,nj->ni", m, d)  # R^T d
        axis = local.mean(axis=0)
        axis /= np.linalg.norm(axis)
        err = np.degrees(np.arccos(np.clip(np.einsum("nij,j,ni->n", m, axis, d), -1, 1)))
        q1, med, q3 = np.percentile(err, [25, 50, 75])
        out.append({"convention": conv, "axis": axis.round(3).tolist(), "median_deg": float(med),
                    "q1_deg": float(q1), "q3_deg": float(q3), "rests": int(d.shape[0])})
    return sorted(out, key=lambda r: r["median_deg"])
