"""``hair plot``: the probability plot of one or more recordings."""

from __future__ import annotations

import argparse
from pathlib import Path


def cmd_plot(args: argparse.Namespace) -> int:
    if args.diff:
        return _diff(args)
    from hair.record.plot import plot_recordings

    paths = [Path(p) / "recording.rrd" if Path(p).is_dir() else Path(p) for p in args.recordings]
    out = plot_recordings(paths, args.output, titles=args.title)
    print(f"wrote {out}")
    return 0


def _diff(args: argparse.Namespace) -> int:
    from hair.errors import InvalidInputError
    from hair.regression.golden_plot import plot_diff, timeline_of

    if len(args.recordings) != 2:
        raise InvalidInputError(f"--diff takes GOLDEN RUN (a golden file, then a run folder or golden file), got "
                                f"{len(args.recordings)} path(s)")
    golden, now = (timeline_of(p) for p in args.recordings)
    print(f"wrote {plot_diff(golden, now, args.output, title=(args.title or [None])[0])}")
    return 0


def add_parser(sub) -> None:
    """The ``plot`` command's flags."""
    plot = sub.add_parser("plot", help="draw the probability plot of one or more recordings")
    plot.add_argument("recordings", nargs="+", help="recording.rrd files or run folders (with --diff: GOLDEN RUN)")
    plot.add_argument("--diff", action="store_true",
                      help="overlay a golden run (hair run --check G --update) and a run folder or golden file, "
                           "the moved segments marked")
    plot.add_argument("-o", "--output", required=True, help="figure file (.png, .svg, .pdf)")
    plot.add_argument("--title", action="append", help="panel title (once per recording)")
    plot.set_defaults(func=cmd_plot, outputs=[("output", "image", "-o")])
