"""Point clouds from files: what an HMD's spatial mapping or a depth sensor exports.

``.ply`` (the vertices' x, y, z; ASCII or binary, read with plyfile), ``.npy`` (an (n, 3) array) and
text (``.csv``, ``.xyz``, ``.txt``: x, y, z in the first three columns, comma or whitespace separated, an
optional header line). Metres, in the HMD's own (gravity-aligned, z up) frame.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hair.errors import InvalidInputError, TraceFormatError
from hair.perception.cloud import check_points

__all__ = ["read_cloud", "CLOUD_SUFFIXES"]

CLOUD_SUFFIXES = (".ply", ".npy", ".csv", ".xyz", ".txt")


def _text(path: Path) -> np.ndarray:
    lines = path.read_text(encoding="utf-8").splitlines()
    rows: list[list[float]] = []
    first = True
    for number, line in enumerate(lines, start=1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        header, first = first, False
        cells = line.replace(",", " ").split()
        try:
            rows.append([float(c) for c in cells[:3]])
        except ValueError:
            if header:
                continue
            got = line.strip()[:60]
            raise TraceFormatError(f"{path}: line {number}: expected x, y, z numbers, got {got!r}") from None
        if len(cells) < 3:
            raise TraceFormatError(f"{path}: line {number}: expected x, y, z, got {len(cells)} value(s)")
    return np.array(rows, dtype=float).reshape(-1, 3)


def read_cloud(path: str | Path) -> np.ndarray:
    """The points of a cloud file [m], shape (n, 3); a clear error naming the file for anything else."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in CLOUD_SUFFIXES:
        raise InvalidInputError(f"{path}: a point cloud must be one of {list(CLOUD_SUFFIXES)}, "
                                f"got {suffix or 'no suffix'!r}")
    if not path.is_file():
        raise InvalidInputError(f"{path}: no such point cloud file")
    try:
        if suffix == ".ply":
            from plyfile import PlyData

            vertex = PlyData.read(str(path))["vertex"]
            points = np.column_stack([np.asarray(vertex[c], dtype=float) for c in ("x", "y", "z")])
        elif suffix == ".npy":
            points = np.load(path, allow_pickle=False)
        else:
            points = _text(path)
    except TraceFormatError:
        raise
    except Exception as exc:  # numpy's, plyfile's (header, element) and decoding errors
        raise TraceFormatError(f"{path}: not a readable {suffix} point cloud ({type(exc).__name__}: {exc})") from None
    points = check_points(points, f"{path.name} points")
    if len(points) == 0:
        raise InvalidInputError(f"{path}: the point cloud is empty")
    return points
