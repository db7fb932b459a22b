"""``hair plot``: the probability plot of one or more recordings."""

from __future__ import annotations

import argparse
from pathlib import Path


def cmd_plot(args: argparse.Namespace) -> int:
    from hair.plot import plot_recordings

    paths = [Path(p) / "recording.rrd" if Path(p).is_dir() else Path(p) for p in args.recordings]
    out = plot_recordings(paths, args.output, titles=args.title)
    print(f"wrote {out}")
    return 0


def add_parser(sub) -> None:
    """The ``plot`` command's flags."""
    plot = sub.add_parser("plot", help="draw the probability plot of one or more recordings")
    plot.add_argument("recordings", nargs="+", help="recording.rrd files or run folders")
    plot.add_argument("-o", "--output", required=True, help="figure file (.png, .svg, .pdf)")
    plot.add_argument("--title", action="append", help="panel title (once per recording)")
    plot.set_defaults(func=cmd_plot, outputs=[("output", "image", "-o")])
