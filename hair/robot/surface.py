"""Points on the arm's surface at given joint angles: the model the HMD's point cloud is registered to.

The link meshes are the URDF's (the same STL meshes MuJoCo draws), loaded by Pinocchio (through coal)
and posed by its forward kinematics; each mesh is sampled once, uniformly by area, from a fixed seed.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pinocchio as pin

from hair.errors import InvalidInputError
from hair.robot.ur5 import robots_share_dir, ur5_urdf_path

__all__ = ["arm_surface"]


@lru_cache(maxsize=1)
def _geometry():
    model, geom = pin.buildModelsFromUrdf(str(ur5_urdf_path()), package_dirs=[str(robots_share_dir().parents[1])],
                                          geometry_types=pin.GeometryType.COLLISION)
    return model, geom


@lru_cache(maxsize=8)
def _link_samples(spacing: float) -> tuple[tuple[int, np.ndarray], ...]:
    """Per mesh geometry: its index and points on its surface in the geometry's own frame, about one
    per ``spacing``² of area."""
    _, geom = _geometry()
    rng = np.random.default_rng(0)
    out = []
    for k, obj in enumerate(geom.geometryObjects):
        mesh = obj.geometry
        if not hasattr(mesh, "tri_indices"):
            continue  # primitive placeholders (ee_link's 5 mm box) carry no surface worth matching
        verts = np.asarray(mesh.vertices())
        tris = np.array([[t[0], t[1], t[2]] for t in (mesh.tri_indices(i) for i in range(mesh.num_tris))])
        a, b, c = verts[tris[:, 0]], verts[tris[:, 1]], verts[tris[:, 2]]
        area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
        n = max(int(area.sum() / spacing**2), 1)
        pick = rng.choice(len(tris), size=n, p=area / area.sum())
        r1, r2 = rng.random(n), rng.random(n)
        s = np.sqrt(r1)
        pts = (1 - s)[:, None] * a[pick] + (s * (1 - r2))[:, None] * b[pick] + (s * r2)[:, None] * c[pick]
        out.append((k, pts))
    return tuple(out)


def arm_surface(q, spacing: float = 0.005) -> np.ndarray:
    """Points on the arm's links in its base frame [m] for joint angles ``q`` (shape (6,)), about one
    per ``spacing``² of surface. Shape (n, 3)."""
    model, geom = _geometry()
    q = np.asarray(q, dtype=float)
    if q.shape != (model.nq,) or not np.isfinite(q).all():
        got = q.tolist() if q.ndim <= 1 else q.shape
        raise InvalidInputError(f"q must be {model.nq} finite joint angles, got {got}")
    if not (isinstance(spacing, (int, float)) and 0.001 <= spacing <= 0.1):
        raise InvalidInputError(f"spacing must be in [0.001, 0.1] m, got {spacing!r}")
    data, gdata = model.createData(), geom.createData()
    pin.framesForwardKinematics(model, data, q)
    pin.updateGeometryPlacements(model, data, geom, gdata)
    parts = []
    for k, pts in _link_samples(float(spacing)):
        M = gdata.oMg[k]
        parts.append(pts @ M.rotation.T + M.translation)
    return np.concatenate(parts)
