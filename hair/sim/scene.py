"""Assemble the workcell from its parts with MuJoCo's MjSpec: the scene (scenes/workcell.xml), the arm
(robots/ur5/ur5.xml, prefix ``ur5/``) on the table's mount site, the goal objects of a layout
(``goal/<name>``) and the worker's rig (prefix ``human/``). Each part owns its model; attaching
prefixes its names, so parts compose without clashes (and a ghost copy of the arm can join later).
"""

from __future__ import annotations

import mujoco

from hair.errors import HairError
from hair.paths import data_dir
from hair.sim.human import human_spec
from hair.sim.layout import Layout

__all__ = ["ARM_PREFIX", "GHOST_PREFIX", "GOAL_PREFIX", "HUMAN_PREFIX", "SceneError", "build_model", "build_spec"]

ARM_PREFIX, HUMAN_PREFIX, GOAL_PREFIX, GHOST_PREFIX = "ur5/", "human/", "goal/", "ghost/"
GHOST_RGBA = (0.35, 0.8, 1.0, 0.3)
HOLOGRAM_RGBA = (0.3, 0.95, 1.0, 0.35)
_SHAPES = {
    "box": mujoco.mjtGeom.mjGEOM_BOX,
    "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
    "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
    "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE,
    "ellipsoid": mujoco.mjtGeom.mjGEOM_ELLIPSOID,
}


class SceneError(HairError):
    """The workcell cannot be assembled or compiled."""


def _load(path) -> mujoco.MjSpec:
    try:
        return mujoco.MjSpec.from_file(str(path))
    except ValueError as exc:
        raise SceneError(f"cannot load {path}: {exc}") from exc


def _add_ghost(spec: mujoco.MjSpec, arm: mujoco.MjSpec) -> None:
    """The ghost: one mocap body per arm link carrying that link's visual mesh, translucent and without
    collisions. It is posed kinematically from the arm's forward kinematics (hair.sim.ghost), so it adds
    no degrees of freedom to the physics."""
    for body in arm.bodies:
        visuals = [g for g in body.geoms if g.classname.name == "visual"]
        if not visuals:
            continue
        ghost = spec.worldbody.add_body(name=f"{GHOST_PREFIX}{body.name}", mocap=True, pos=[0, 0, -2])
        for geom in visuals:
            ghost.add_geom(name=f"{GHOST_PREFIX}{geom.name}", type=mujoco.mjtGeom.mjGEOM_MESH,
                           meshname=f"{ARM_PREFIX}{geom.meshname}", pos=geom.pos, quat=geom.quat,
                           rgba=list(GHOST_RGBA), contype=0, conaffinity=0, group=1)


def build_spec(layout: Layout, ghost: bool = True, left_hand: bool = False) -> mujoco.MjSpec:
    """The workcell's spec for ``layout`` (not yet compiled); with the ghost arm and the goal hologram
    unless ``ghost`` is False, and the worker's left hand if ``left_hand``."""
    spec = _load(data_dir("scenes") / "workcell.xml")
    _fit_table(spec, layout)
    arm = _load(data_dir("robots") / "ur5" / "ur5.xml")
    spec.attach(arm, prefix=ARM_PREFIX, site=spec.site("arm_mount"))
    if ghost:
        _add_ghost(spec, _load(data_dir("robots") / "ur5" / "ur5.xml"))
        holo = spec.worldbody.add_body(name="hologram", mocap=True, pos=[0, 0, -1])
        holo.add_geom(name="hologram", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.045, 0, 0], rgba=list(HOLOGRAM_RGBA),
                      contype=0, conaffinity=0, group=1)
        holo.add_geom(name="hologram_ring", type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.08, 0.002, 0],
                      rgba=list(HOLOGRAM_RGBA), contype=0, conaffinity=0, group=1)
    for obj in layout.objects:
        body = spec.worldbody.add_body(name=f"{GOAL_PREFIX}{obj.name}", pos=list(obj.position))
        size = list(obj.size) + [0.0] * (3 - len(obj.size))
        body.add_geom(name=f"{GOAL_PREFIX}{obj.name}", type=_SHAPES[obj.shape], size=size, rgba=list(obj.rgba))
        body.add_site(name=f"{GOAL_PREFIX}{obj.name}", size=[0.005, 0, 0], group=4)
    spec.attach(human_spec(left_hand), prefix=HUMAN_PREFIX, frame=spec.worldbody.add_frame())
    _filter_contacts(spec)
    return spec


TABLE_NEAR_X = 0.2
"""The table's near edge [m] (scenes/workcell.xml), where the worker stands."""


def _fit_table(spec: mujoco.MjSpec, layout: Layout) -> None:
    """Move the arm's mount and stretch the table to the layout's ``arm_mount`` and ``table_far_x``."""
    if layout.arm_mount is not None:
        site = spec.site("arm_mount")
        site.pos = [layout.arm_mount[0], layout.arm_mount[1], site.pos[2]]
    if layout.table_far_x is not None:
        table = spec.body("table")
        half = 0.5 * (layout.table_far_x - TABLE_NEAR_X)
        centre = TABLE_NEAR_X + half - table.pos[0]  # in the table body's frame
        top = spec.geom("table_top")
        top.size = [half, top.size[1], top.size[2]]
        top.pos = [centre, top.pos[1], top.pos[2]]
        for k in range(1, 5):
            leg = spec.geom(f"table_leg_{k}")
            leg.pos = [centre + (half - 0.05) * (1 if leg.pos[0] > 0 else -1), leg.pos[1], leg.pos[2]]


def _filter_contacts(spec: mujoco.MjSpec) -> None:
    """Only the arm's collision geoms touch the environment (table, floor, goals); the arm does not
    collide with itself (planning keeps it clear) and the worker collides with nothing. This keeps the
    collision pass cheap at 1 kHz: MuJoCo then tests arm-vs-environment pairs only."""
    for geom in spec.geoms:
        if geom.contype == 0 and geom.conaffinity == 0:
            continue  # visual-only
        if geom.name.startswith(ARM_PREFIX):
            geom.contype, geom.conaffinity = 1, 0
        elif geom.name in _OUT_OF_REACH:
            geom.contype, geom.conaffinity = 0, 0
        else:
            geom.contype, geom.conaffinity = 0, 1
    # The base stands on the table and the shoulder turns just above it: never a contact to resolve.
    for link in ("base_link", "shoulder_link"):
        spec.add_exclude(bodyname1=f"{ARM_PREFIX}{link}", bodyname2="table")


_OUT_OF_REACH = ("floor", "table_leg_1", "table_leg_2", "table_leg_3", "table_leg_4")
"""Environment geoms below the table top, which the arm on top of it cannot reach."""


def build_model(layout: Layout, timestep: float = 0.001, ghost: bool = True, left_hand: bool = False) -> mujoco.MjModel:
    """Compile the workcell; physics step ``timestep`` [s]."""
    if not timestep > 0:
        raise SceneError(f"timestep must be > 0 s, got {timestep}")
    spec = build_spec(layout, ghost, left_hand)
    spec.option.timestep = timestep
    try:
        return spec.compile()
    except ValueError as exc:
        raise SceneError(f"the workcell does not compile: {exc}") from exc
