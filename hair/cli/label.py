"""``hair label``: the reaches of a trace, from the hand's motion."""

from __future__ import annotations

import argparse


def cmd_label(args: argparse.Namespace) -> int:
    from hair.bench.labels import label_reaches
    from hair.formats.trace import read_goals, read_trace, write_reaches

    reaches = label_reaches(read_trace(args.trace), read_goals(args.goals), near_m=args.near_m, speed_on=args.speed_on)
    print(f"{len(reaches)} reaches (hand motions ending within {args.near_m} m of a goal):")
    for r in reaches:
        print(f"  {r.t_start:7.3f} - {r.t_end:7.3f} s  {r.goal}")
    if args.output:
        write_reaches(args.output, reaches)
        print(f"wrote {args.output}")
    return 0


def add_parser(sub) -> None:
    """The ``label`` command's flags."""
    lab = sub.add_parser("label", help="label the reaches of a trace from the hand's motion (a reaches file)")
    lab.add_argument("trace", help="trace CSV (see hair.formats.trace)")
    lab.add_argument("--goals", required=True, help="goals file (.json or .toml)")
    lab.add_argument("--near-m", type=float, default=0.05,
                     help="a motion ending within this distance of a goal is a reach to it [m] (default 0.05)")
    lab.add_argument("--speed-on", type=float, default=0.15,
                     help="the hand moves while faster than this [m/s] (default 0.15)")
    lab.add_argument("-o", "--output", help="write the reaches file (t_start,t_end,goal) here")
    lab.set_defaults(func=cmd_label, outputs=[("output", "file", "-o")])
