"""``hair import vicon|bvh|rosbag FILE... -o DIR``: real recordings as session folders (its flags beside
its handler, the layout issue 17 asks of every command)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hair.errors import InvalidInputError
from hair.importers.motion import Motion
from hair.importers.names import DEFAULT_HANDS
from hair.importers.session import SessionOptions, import_sessions
from hair.importers.units import size_warning

__all__ = ["add_import_parser"]


def _triple(text: str) -> tuple[float, float, float]:
    try:
        values = tuple(float(x) for x in text.split(","))
    except ValueError:
        values = ()
    if len(values) != 3:
        raise argparse.ArgumentTypeError(f"expected X,Y,Z (three numbers), got {text!r}")
    return values  # type: ignore[return-value]


def _names(paths: list[Path]) -> list[str]:
    """Session names: the file stems, prefixed by their folder where stems repeat."""
    stems = [p.stem for p in paths]
    if len(set(stems)) == len(stems):
        return stems
    return [f"{p.parent.name}_{p.stem}" for p in paths]


def _hands(args: argparse.Namespace) -> dict[str, str] | None:
    """The hands named on the command line (an unnamed one keeps its default, '' drops it); None when
    neither is named: the defaults the file has."""
    given = {h: seg for h, seg in (("right", args.right), ("left", args.left)) if seg is not None}
    if not given:
        return None
    return {h: seg for h, seg in ((h, given.get(h, DEFAULT_HANDS[h])) for h in DEFAULT_HANDS) if seg}


def _read(args: argparse.Namespace, path: Path) -> Motion:
    forward = {"forward": args.forward} if args.forward else {}
    if args.format == "vicon":
        from hair.importers.vicon import read_vicon

        return read_vicon(path, head=args.head, hands=_hands(args) or None, **forward)
    if args.format == "bvh":
        from hair.importers.bvh import read_bvh

        return read_bvh(path, head=args.head, hands=_hands(args) or None, up=args.up, scale=args.scale, **forward)
    from hair.importers.rosbag import read_rosbag

    hands = {h: seg for h, seg in (("right", args.right), ("left", args.left)) if seg}  # a bag's sources are named
    return read_rosbag(path, head=args.head or None, hands=hands, **forward)


def _cmd_import(args: argparse.Namespace) -> int:
    paths = [Path(p) for p in args.files]
    options = SessionOptions(rate=args.rate, goals=args.goals, eps=args.eps, min_visits=args.min_visits,
                             near_m=args.near_m, min_reach_m=args.min_reach_m)
    if args.format == "rosbag" and not (args.right or args.left):
        raise InvalidInputError("rosbag: name the hand sources, --right TOPIC and/or --left TOPIC (or tf:FRAME)")
    motions = [(name, _read(args, p)) for name, p in zip(_names(paths), paths)]
    for _, motion in motions:
        if "read from" in motion.unit:
            print(f"{motion.source}: lengths in {motion.unit}")
        warning = size_warning(motion)
        if warning:
            print(f"hair: warning: {warning}", file=sys.stderr)
    goals, reaches = import_sessions(motions, args.output, options)
    print(f"{len(goals)} goals" + ("" if args.goals else f" (where the hands rested, DBSCAN eps {args.eps:g} m)") + ":")
    for g in goals:
        print(f"  {g.id:<10} " + " ".join(f"{x:7.3f}" for x in g.position))
    for name, rs in reaches.items():
        print(f"  {Path(args.output) / name}: {len(rs)} reaches")
    print(f"wrote {sum(map(len, reaches.values()))} reaches in {len(reaches)} sessions under {args.output} "
          f"(score them: hair bench quality --sessions {args.output})")
    return 0


def add_import_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``hair import`` on the top-level subparsers."""
    imp = sub.add_parser("import", help="import real recordings (Vicon CSV, BVH, ROS bags) as session folders")
    formats = imp.add_subparsers(dest="format", required=True)
    for fmt, help_, head in (("vicon", "Vicon Nexus CSV exports (segment angles and translations)", "head"),
                             ("bvh", "BVH motion capture files", "head"),
                             ("rosbag", "ROS 1 .bag files or ROS 2 bag folders", "")):
        p = formats.add_parser(fmt, help=help_)
        p.add_argument("files", nargs="+", help="recordings of one cell (the goals are found over all of them)")
        p.add_argument("-o", "--output", required=True, help="folder for the sessions (one subfolder per file)")
        p.add_argument("--rate", type=float, metavar="HZ", help="resample as an HMD delivers, e.g. 20, 30, 60 Hz")
        p.add_argument("--goals", help="goals file (.json/.toml) to use instead of finding where the hands rest")
        p.add_argument("--eps", type=float, default=0.05, help="DBSCAN radius of one goal's rests [m] (default 0.05)")
        p.add_argument("--min-visits", type=int, default=2, help="rests that make a goal (default 2)")
        p.add_argument("--min-reach-m", type=float, default=0.0,
                       help="rests nearer the head than this horizontally make no goal [m] (default 0: off)")
        p.add_argument("--near-m", type=float, default=0.08,
                       help="a motion ending within this of a goal is a reach to it [m] (default 0.08)")
        p.add_argument("--forward", type=_triple, metavar="X,Y,Z", help="the HMD's forward axis in the head's frame")
        if fmt == "rosbag":
            p.add_argument("--head", default="", help="head source: /topic, /topic[i] (PoseArray) or tf:FRAME")
            p.add_argument("--right", help="right hand source (as --head)")
            p.add_argument("--left", help="left hand source (as --head)")
        else:
            p.add_argument("--head", default=head, help=f"head segment ('' for none; default {head})")
            p.add_argument("--right", help="right hand segment ('' for none; default right_hand if the file has it)")
            p.add_argument("--left", help="left hand segment ('' for none; default left_hand if the file has it)")
        if fmt == "bvh":
            p.add_argument("--up", choices=["y", "z"], default="y", help="the file's up axis (default y)")
            p.add_argument("--scale", type=float, default=None,
                           help="the file's unit as a factor to metres, e.g. 0.01 for cm (default: read from "
                                "the size of the person in it)")
        p.set_defaults(func=_cmd_import)
