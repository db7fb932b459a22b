"""Point clouds, RGB-D images and poses from files: what an HMD's spatial mapping or depth sensor exports.

``.ply`` (the vertices' x, y, z; ASCII or binary, read with plyfile), ``.npy`` (an (n, 3) array) and
text (``.csv``, ``.xyz``, ``.txt``: x, y, z in the first three columns, comma or whitespace separated, an
optional header line). Metres, in the HMD's own (gravity-aligned, z up) frame.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hair.errors import InvalidInputError, TraceFormatError
from hair.perception.cloud import check_points

__all__ = ["CLOUD_SUFFIXES", "read_cloud", "read_image", "read_pose"]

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
    except Exception as exc:  # noqa: BLE001 - numpy's, plyfile's (header, element) and decoding errors
        raise TraceFormatError(f"{path}: not a readable {suffix} point cloud ({type(exc).__name__}: {exc})") from None
    points = check_points(points, f"{path.name} points")
    if len(points) == 0:
        raise InvalidInputError(f"{path}: the point cloud is empty")
    return points


def read_image(path: str | Path, what: str, scale: float | None = None) -> np.ndarray:
    """An image file as an array: ``.npy`` as stored; ``.png``/``.jpg`` through Pillow (colour as uint8
    (h, w, 3); a single-channel image times ``scale``, e.g. a 16-bit depth PNG in millimetres with
    ``scale`` 0.001 for metres). ``what`` names the image in errors."""
    path = Path(path)
    if not path.is_file():
        raise InvalidInputError(f"{what}: no such image file {path}")
    try:
        if path.suffix.lower() == ".npy":
            img = np.load(path, allow_pickle=False)
        elif path.suffix.lower() in (".png", ".jpg", ".jpeg"):
            from PIL import Image

            with Image.open(path) as im:
                img = np.array(im.convert("RGB") if im.mode in ("RGBA", "P", "LA", "L") and scale is None else im)
        else:
            raise InvalidInputError(f"{what}: {path} must be .npy, .png or .jpg")
    except InvalidInputError:
        raise
    except Exception as exc:  # noqa: BLE001 - Pillow's and numpy's decoding errors
        raise TraceFormatError(f"{what}: {path} is not a readable image ({type(exc).__name__}: {exc})") from None
    if scale is not None and img.ndim == 2 and img.dtype.kind in "ui":
        img = img.astype(float) * scale
    if not np.isfinite(np.asarray(img, dtype=float)).all():
        raise InvalidInputError(f"{what}: {path} holds non-finite values")
    return img


def read_pose(path: str | Path) -> np.ndarray:
    """A 4x4 rigid pose from JSON: ``{"T_world_camera": [[...], ...]}`` or the bare 4x4 list."""
    import json

    from hair.perception.cloud import check_pose

    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise TraceFormatError(f"pose file {path} is not readable JSON ({type(exc).__name__}: {exc})") from None
    if isinstance(data, dict):
        data = data.get("T_world_camera", data.get("T"))
    return check_pose(data if data is not None else [], f"pose in {path}")
