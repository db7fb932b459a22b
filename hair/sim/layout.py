"""Goal layouts as data: names, shapes, sizes, colours and positions of the goal objects.

A layout file (``scenes/layouts/<name>.json``)::

    {"name": "paper_arc", "description": "...",
     "goals": [{"name": "cube", "shape": "box", "size": [0.03, 0.03, 0.03],
                "rgba": [0.8, 0.15, 0.15, 1], "position": [0.55, 0.0, 0.78]}, ...]}

Optional: ``"arm_mount": [x, y]``, where the arm's base stands on the table top (default: the scene's,
0.85 m from the worker), and ``"table_far_x"``, the table's far edge [m] (default 1.1), for cells with
the arm further away.

``size`` follows MuJoCo's geom sizes for the shape (half extents, radius, radius and half height).
``position`` is the object's centre in the world frame [m]. The goal point the estimator uses, and
where a reaching palm ends, is the object's grasp point: the centre of its top face, raised by half a
palm's thickness (a hand resting on the object).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from hair.errors import InvalidInputError, UnknownNameError
from hair.paths import data_dir
from hair.types import Goal, as_vector3

__all__ = ["SHAPES", "GoalObject", "Layout", "layout_names", "load_layout"]

SHAPES = {"box": 3, "sphere": 1, "cylinder": 2, "capsule": 2, "ellipsoid": 3}
"""Supported shapes and how many size values each takes."""
PALM_HALF_THICKNESS = 0.012
_TOP = {"box": lambda s: s[2], "sphere": lambda s: s[0], "cylinder": lambda s: s[1],
        "capsule": lambda s: s[0] + s[1], "ellipsoid": lambda s: s[2]}


@dataclass(frozen=True)
class GoalObject:
    """One goal object of a layout."""

    name: str
    shape: str
    size: tuple[float, ...]
    rgba: tuple[float, float, float, float]
    position: tuple[float, float, float]

    def __post_init__(self) -> None:
        where = f"goal {self.name!r}"
        if self.shape not in SHAPES:
            raise InvalidInputError(f"{where}: shape must be one of {sorted(SHAPES)}, got {self.shape!r}")
        if len(self.size) != SHAPES[self.shape] or any(not s > 0 for s in self.size):
            raise InvalidInputError(
                f"{where}: a {self.shape} needs {SHAPES[self.shape]} positive sizes, got {list(self.size)}"
            )
        if len(self.rgba) != 4 or any(not 0 <= c <= 1 for c in self.rgba):
            raise InvalidInputError(f"{where}: rgba must be 4 values in [0, 1], got {list(self.rgba)}")
        object.__setattr__(self, "position", tuple(as_vector3(self.position, f"{where}.position").tolist()))

    @property
    def grasp_point(self) -> tuple[float, float, float]:
        """Top-face centre plus half a palm's thickness [m]: where the palm rests on the object."""
        x, y, z = self.position
        return (x, y, z + _TOP[self.shape](self.size) + PALM_HALF_THICKNESS)

    @property
    def goal(self) -> Goal:
        """The estimator's view of this object: its grasp point."""
        return Goal(self.name, self.grasp_point)


@dataclass(frozen=True)
class Layout:
    """A named set of goal objects."""

    name: str
    description: str
    objects: tuple[GoalObject, ...]
    arm_mount: tuple[float, float] | None = None
    table_far_x: float | None = None

    def __post_init__(self) -> None:
        if self.arm_mount is not None:
            mount = tuple(float(v) for v in self.arm_mount)
            if len(mount) != 2 or not all(math.isfinite(v) for v in mount):
                raise InvalidInputError(f"layout {self.name!r}: arm_mount must be [x, y] in metres, got {self.arm_mount!r}")
            object.__setattr__(self, "arm_mount", mount)
        if self.table_far_x is not None and not (isinstance(self.table_far_x, (int, float))
                                                 and math.isfinite(self.table_far_x) and 0.6 <= self.table_far_x <= 3.0):
            raise InvalidInputError(f"layout {self.name!r}: table_far_x must be in [0.6, 3] m, got {self.table_far_x!r}")
        names = [o.name for o in self.objects]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise InvalidInputError(f"layout {self.name!r}: duplicate goal names {dup}")

    @property
    def goals(self) -> list[Goal]:
        return [o.goal for o in self.objects]

    def object(self, name: str) -> GoalObject:
        for o in self.objects:
            if o.name == name:
                return o
        raise UnknownNameError(f"layout {self.name!r} has no goal {name!r}; goals: {[o.name for o in self.objects]}")


def layout_names() -> list[str]:
    return sorted(p.stem for p in (data_dir("scenes") / "layouts").glob("*.json"))


def load_layout(name_or_path: str | Path) -> Layout:
    """A layout by name (``scenes/layouts/<name>.json``) or by path."""
    path = Path(name_or_path)
    if path.suffix != ".json":
        path = data_dir("scenes") / "layouts" / f"{name_or_path}.json"
        if not path.is_file():
            raise UnknownNameError(f"unknown layout {str(name_or_path)!r}; layouts: {layout_names()}")
    try:
        data = json.loads(path.read_text())
        objects = tuple(
            GoalObject(g["name"], g["shape"], tuple(g["size"]), tuple(g["rgba"]), tuple(g["position"]))
            for g in data["goals"]
        )
        return Layout(data.get("name", path.stem), data.get("description", ""), objects,
                      None if data.get("arm_mount") is None else tuple(data["arm_mount"]), data.get("table_far_x"))
    except (OSError, json.JSONDecodeError, KeyError, TypeError) as exc:
        raise InvalidInputError(f"layout file {path} is broken: {exc!r}") from exc
