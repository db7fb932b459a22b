"""The ``hair`` command: one module per command (its flags beside its handler), and ``main``."""

from __future__ import annotations

import argparse
import os
import signal
import sys
import threading
import warnings
from collections.abc import Sequence

from hair.cli import bench, calibrate, estimate, label, listing, live, perception, plot, run, sweep, tune, view
from hair.cli.common import long_segments, parse_params
from hair.errors import HairError
from hair.formats.outputs import check_output_dir, check_output_file

__all__ = ["build_parser", "long_segments", "main", "parse_params"]

DESCRIPTION = ("HAIR: which goal a worker wearing a head-mounted display reaches for, from the HMD pose, its gaze "
               "and the tracked hands; a MuJoCo workcell whose arm reacts to it; Rerun recordings; benchmarks.")


def _version() -> str:
    from hair import __version__

    return __version__


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="hair", description=DESCRIPTION)
    parser.add_argument("--version", action="version", version=f"hair {_version()}")
    sub = parser.add_subparsers(dest="command", required=True)
    for command in (estimate, label, run, sweep, tune, calibrate, view, plot, bench, perception, live):
        command.add_parser(sub)
    from hair.importers.command import add_import_parser

    add_import_parser(sub)
    listing.add_parser(sub)
    return parser


_IMAGES = (".png", ".svg", ".pdf", ".jpg", ".jpeg")


def check_outputs(args: argparse.Namespace) -> None:
    """Refuse, before any work, every output path of the command that cannot be written
    (:mod:`hair.formats.outputs`): ``args.outputs`` lists (attribute, kind, option) with kind ``file``, ``image``,
    ``dir`` or a file suffix such as ``.rrd``."""
    for attr, kind, option in getattr(args, "outputs", ()):
        value = getattr(args, attr, None)
        if not value or value == "-":
            continue
        if kind == "dir":
            check_output_dir(value, option)
        else:
            check_output_file(value, option, _IMAGES if kind == "image" else None if kind == "file" else (kind,))


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Warnings as one line on stderr (``warning: ...``), not Python's two with a source line."""
    print(f"warning: {message}", file=sys.stderr)


def _terminate(signum, frame) -> None:
    """SIGTERM (``timeout``, a scheduler, ``kill``) ends a command as Ctrl-C does: summaries written and
    marked interrupted, recordings closed, children ended."""
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _terminate)
    warnings.showwarning = _show_warning
    try:
        check_outputs(args)
        return int(args.func(args))
    except HairError as exc:
        print(f"hair: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # the reader went away (e.g. `hair estimate ... | head`): not an error of ours
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - so the interpreter's final flush stays quiet
        return 0
