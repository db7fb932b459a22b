"""``hair reference`` and ``hair detect``: the arm referenced in an HMD point cloud, the goals detected in an RGB-D frame."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from hair.cli.common import numbers
from hair.errors import InvalidInputError
from hair.formats.outputs import atomic_write_text


def cmd_reference(args: argparse.Namespace) -> int:
    import json

    import numpy as np

    from hair.perception import ReferencingError, reference
    from hair.perception.io import read_cloud
    from hair.robot.surface import arm_surface
    from hair.robot.ur5 import HOME_QPOS

    cloud = read_cloud(args.cloud)
    x, y, z, yaw = args.guess
    c, s = math.cos(math.radians(yaw)), math.sin(math.radians(yaw))
    guess = np.array([[c, -s, 0.0, x], [s, c, 0.0, y], [0.0, 0.0, 1.0, z], [0.0, 0.0, 0.0, 1.0]])
    model = arm_surface(HOME_QPOS if args.joints is None else args.joints)
    try:
        fit = reference(cloud, model, guess, margin=args.margin, inlier_m=args.inlier_m, max_turn_deg=args.max_turn_deg)
        status = 0
    except ReferencingError as exc:
        print(f"hair: error: {exc}", file=sys.stderr)
        if exc.result is None:
            return 1
        fit, status = exc.result, 1
    T = fit.T_cloud_base
    out = {"status": "ok" if status == 0 else "failed", "cloud": str(args.cloud), "points": len(cloud),
           "T_cloud_base": T.tolist(), "fitness": fit.fitness, "rmse_m": fit.rmse_m, "inliers": fit.inliers,
           "correction_m": fit.correction_m, "correction_deg": math.degrees(fit.correction_rad)}
    yaw_out = math.degrees(math.atan2(T[1, 0], T[0, 0]))
    print(f"base at ({T[0, 3]:.4f}, {T[1, 3]:.4f}, {T[2, 3]:.4f}) m, heading {yaw_out:.2f} deg; fitness {fit.fitness:.3f}, "
          f"rmse {fit.rmse_m * 1000:.1f} mm; moved the guess by {fit.correction_m * 100:.1f} cm / "
          f"{math.degrees(fit.correction_rad):.1f} deg")
    if args.output:
        Path(args.output).parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(args.output, json.dumps(out, indent=2) + "\n")
        print(f"wrote {args.output}")
    if args.rrd:
        from hair.record import Recorder

        recorder = Recorder(args.rrd)
        recorder.referencing(cloud, model, guess, T)
        recorder.close()
        print(f"wrote {args.rrd}")
    return status


def cmd_detect(args: argparse.Namespace) -> int:
    from hair.formats.trace import write_goals
    from hair.perception import detect_goals
    from hair.perception.io import read_image, read_pose
    from hair.sim.layout import load_layout
    from hair.sim.survey import goal_specs
    from hair.types import Intrinsics

    layout = load_layout(args.layout)
    rgb = read_image(args.rgb, "rgb")
    depth = read_image(args.depth, "depth", scale=args.depth_scale)
    if rgb.ndim != 3 or rgb.shape[2] != 3 or depth.shape != rgb.shape[:2]:
        raise InvalidInputError(f"--rgb must be (h, w, 3) and --depth (h, w) of the same size, got {rgb.shape} "
                                f"and {depth.shape}")
    fx, fy, cx, cy = args.intrinsics
    intrinsics = Intrinsics(rgb.shape[1], rgb.shape[0], fx, fy, cx, cy)
    pose = read_pose(args.pose)
    found = detect_goals(rgb, depth, intrinsics, pose, goal_specs(layout))
    goals = [found[o.name].goal for o in layout.objects if o.name in found]
    for g in goals:
        print(f"  {g.id:16s} ({g.position[0]:.4f}, {g.position[1]:.4f}, {g.position[2]:.4f}) m, "
              f"{found[g.id].pixels} px")
    write_goals(args.output, goals)
    print(f"wrote {len(goals)} goal(s) to {args.output}")
    missing = [o.name for o in layout.objects if o.name not in found]
    if missing:
        print(f"hair: error: not seen: {missing}", file=sys.stderr)
        return 1
    return 0


def add_parser(sub) -> None:
    """The ``perception`` command's flags."""
    ref = sub.add_parser("reference", help="reference the arm in an HMD point cloud from a rough guess")
    ref.add_argument("cloud", help="the HMD's point cloud (.ply, .npy, .csv/.xyz/.txt; metres, z up)")
    ref.add_argument("--guess", required=True, type=numbers(4, "--guess", "X,Y,Z,YAW_DEG"), metavar="X,Y,Z,YAW_DEG",
                     help="the user's guess of the arm's base in the cloud's frame: position [m] and heading [deg]")
    ref.add_argument("--joints", type=numbers(6, "--joints", "Q1,...,Q6"), metavar="Q1,...,Q6",
                     help="the arm's joint angles [rad] when the cloud was taken (default: home)")
    ref.add_argument("--margin", type=float, default=0.12, help="crop radius around the guessed arm [m] (default 0.12)")
    ref.add_argument("--inlier-m", type=float, default=0.01,
                     help="a point within this distance of the arm fits [m] (default 0.01; about 2.5 x the sensor's noise)")
    ref.add_argument("--max-turn-deg", type=float, default=90.0,
                     help="refuse a fit turned further than this from the guessed heading [deg] (default 90: the arm "
                          "is nearly symmetric about its vertical axis)")
    ref.add_argument("--rrd", help="also record the cloud and the arm at the guess and as referenced to this .rrd")
    ref.add_argument("-o", "--output", help="write the result (T_cloud_base and fit figures) to this JSON file")
    ref.set_defaults(func=cmd_reference, outputs=[("output", "file", "-o"), ("rrd", ".rrd", "--rrd")])

    det = sub.add_parser("detect", help="detect the goal objects in an RGB-D frame and write a goals file")
    det.add_argument("--rgb", required=True, help="colour image (.png, .jpg or an (h, w, 3) uint8 .npy)")
    det.add_argument("--depth", required=True, help="depth registered to it: .npy in metres, or a 16-bit .png")
    det.add_argument("--depth-scale", type=float, default=0.001,
                     help="metres per unit of a .png depth image (default 0.001: millimetres)")
    det.add_argument("--intrinsics", required=True, type=numbers(4, "--intrinsics", "FX,FY,CX,CY"),
                     metavar="FX,FY,CX,CY", help="pinhole intrinsics in pixels (OpenCV axes)")
    det.add_argument("--pose", required=True,
                     help="JSON file with the camera's 4x4 pose (T_world_camera, OpenCV axes) in the HMD's "
                          "gravity-aligned world frame (z up: objects' tops are found along it)")
    det.add_argument("--layout", required=True,
                     help="the goal objects to look for: a layout name (see scenes/layouts) or a layout .json")
    det.add_argument("-o", "--output", required=True, help="goals file to write (.json), for hair estimate --goals")
    det.set_defaults(func=cmd_detect, outputs=[("output", "file", "-o")])
