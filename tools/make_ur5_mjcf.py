"""Make robots/ur5/ur5.xml from example-robot-data's UR5 URDF (the one Pinocchio loads).

1. MuJoCo's own URDF importer (``MjSpec.from_string``) reads the URDF, keeping fixed links as bodies
   (``fusestatic="false"``) so ``tool0`` survives. The URDF's visual meshes are COLLADA, which MuJoCo
   cannot read, so the collision STLs serve both classes.
2. The spec gains what the URDF lacks: default classes ``visual`` and ``collision``, joint damping and
   armature, one position actuator per joint (gains below; force limits from the URDF's efforts),
   gravity compensation on the links, a ``home`` keyframe and a ``tool0`` site at the URDF's tool frame.
3. The seven STL meshes are copied from the installed package into robots/ur5/assets/.

    python tools/make_ur5_mjcf.py [--out robots/ur5]
"""

from __future__ import annotations

import argparse
import re
import shutil
from pathlib import Path

import mujoco

from hair.robot.ur5 import ARM_JOINTS, HOME_QPOS, ur5_urdf_path

# Position-actuator stiffness [N m / rad], critically damped (dampratio 1): stiff enough that the arm
# tracks a jerk-limited trajectory within millimetres, stable at dt = 1 ms.
KP = {"shoulder_pan_joint": 3000.0, "shoulder_lift_joint": 3000.0, "elbow_joint": 2000.0,
      "wrist_1_joint": 500.0, "wrist_2_joint": 500.0, "wrist_3_joint": 300.0}
JOINT_DAMPING, ARMATURE = 2.0, 0.1
ARM_RGBA = (0.72, 0.74, 0.77, 1.0)
CAP_RGBA = (0.16, 0.33, 0.6, 1.0)  # UR-blue joint caps
CAPPED = ("shoulder", "wrist1", "wrist2")
HEADER = ("<!-- UR5 (CB-series) made by tools/make_ur5_mjcf.py from example-robot-data's\n"
          "     ur_description/urdf/ur5_robot.urdf. Do not edit by hand; re-run the tool. -->\n")


def _import_urdf(urdf_path: Path, meshdir: Path) -> mujoco.MjSpec:
    urdf = urdf_path.read_text()
    opening = urdf.index(">", urdf.index("<robot")) + 1
    ext = (f'<mujoco><compiler meshdir="{meshdir}" fusestatic="false" discardvisual="true" '
           'strippath="true"/></mujoco>')
    return mujoco.MjSpec.from_string(urdf[:opening] + ext + urdf[opening:])


def build(out: Path) -> Path:
    urdf_path = ur5_urdf_path()
    meshdir = urdf_path.parents[1] / "meshes" / "ur5" / "collision"
    spec = _import_urdf(urdf_path, meshdir)
    spec.modelname = "ur5"
    spec.compiler.discardvisual = False  # the importer's setting would drop the visual class on compile

    visual = spec.add_default("visual", spec.default)
    visual.geom.type = mujoco.mjtGeom.mjGEOM_MESH
    visual.geom.contype = 0
    visual.geom.conaffinity = 0
    visual.geom.group = 2
    visual.geom.rgba = ARM_RGBA
    collision = spec.add_default("collision", spec.default)
    collision.geom.group = 3
    collision.geom.rgba = (0.8, 0.3, 0.3, 0.4)

    assets = out / "assets"
    assets.mkdir(parents=True, exist_ok=True)
    for mesh in spec.meshes:
        shutil.copyfile(meshdir / mesh.file, assets / mesh.file)
    spec.meshdir = "assets"
    spec.modelfiledir = str(out.resolve())

    for body in spec.bodies:
        if body.name == "world":
            continue
        if body.mass > 0:
            body.gravcomp = 1.0
        for geom in list(body.geoms):
            geom.classname = collision
            geom.name = f"{body.name}_collision"
            geom.group = 3  # the importer wrote group and colour on the geom itself; the class decides
            geom.rgba = collision.geom.rgba
            if geom.type == mujoco.mjtGeom.mjGEOM_MESH:
                body.add_geom(default=visual, name=f"{body.name}_visual", meshname=geom.meshname,
                                    type=mujoco.mjtGeom.mjGEOM_MESH, pos=geom.pos, quat=geom.quat,
                                    rgba=CAP_RGBA if geom.meshname in CAPPED else ARM_RGBA)
    spec.body("tool0").add_site(name="tool0", size=[0.01, 0.01, 0.01], rgba=[1.0, 0.5, 0.0, 1.0], group=4)

    for name in ARM_JOINTS:
        joint = spec.joint(name)
        joint.damping = [JOINT_DAMPING, 0.0, 0.0]  # MuJoCo 4: (linear, higher-order terms)
        joint.armature = ARMATURE
        effort = float(joint.actfrcrange[1])
        act = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=KP[name], dampratio=1.0)
        act.forcerange = [-effort, effort]
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.ctrlrange = joint.range
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    spec.add_key(name="home", qpos=list(HOME_QPOS), ctrl=list(HOME_QPOS))

    path = out / "ur5.xml"
    # MjSpec writes <size nkey="1"/>, which would clash with the size of any scene attaching the arm.
    xml = re.sub(r'\n\s*<size nkey="\d+"/>\n', "\n", spec.to_xml())
    path.write_text(HEADER + xml)
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="robots/ur5", type=Path)
    args = parser.parse_args()
    path = build(args.out)
    model = mujoco.MjModel.from_xml_path(str(path))
    print(f"wrote {path}: {model.nbody} bodies, {model.njnt} joints, {model.nu} actuators, {model.nmesh} meshes")


if __name__ == "__main__":
    main()
