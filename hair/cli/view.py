"""``hair view``: a recording in the Rerun viewer, native or served to a browser."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from hair.cli.common import NO_DISPLAY, no_display
from hair.errors import InvalidInputError


def _check_port_free(host: str, port: int) -> None:
    """Refuse a port something already listens on (e.g. a viewer left running), rather than say we serve
    and then exit."""
    import socket

    if port == 0:
        return
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except socket.gaierror as exc:
        raise InvalidInputError(f"--bind {host}: not an address here ({exc})") from None
    family, kind, _, _, address = infos[0]
    with socket.socket(family, kind) as sock:
        try:
            sock.bind(address)
        except OSError:
            raise InvalidInputError(f"port {port} on {host} is in use (another viewer still serving? `hair view` "
                                    "stops its own on Ctrl-C or SIGTERM); give another with --web-port/--port") from None


def cmd_view(args: argparse.Namespace) -> int:
    import subprocess

    path, viewer = _recording_and_viewer(args)
    command = [viewer, str(path)]
    if args.web:  # no display needed here: the viewer runs in a browser, e.g. through an ssh tunnel
        command += _web_arguments(args)
        print(f"serving the web viewer at http://{args.bind}:{args.web_port} (Ctrl-C stops it)", flush=True)
    # Its own process group: the `rerun` command is a launcher whose viewer process would outlive it.
    viewer_proc = subprocess.Popen(command, start_new_session=hasattr(os, "killpg"))
    try:
        return viewer_proc.wait()
    except KeyboardInterrupt:  # stop the viewer with us, not leave it serving
        _stop(viewer_proc)
        return 130


def _recording_and_viewer(args: argparse.Namespace) -> tuple[Path, str]:
    """The recording to open (a run folder stands for its recording.rrd) and the viewer to open it with."""
    import shutil

    path = Path(args.path)
    if path.is_dir():
        path = path / "recording.rrd"
    if not path.is_file():
        raise InvalidInputError(f"no recording at {path}")
    viewer = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    if not Path(viewer).exists():
        raise InvalidInputError("the Rerun viewer (the `rerun` command of rerun-sdk) is not installed")
    if not args.web and no_display():
        raise InvalidInputError(f"{NO_DISPLAY} for the native viewer: "
                                f"`hair view {args.path} --web` serves it to a browser instead (e.g. through an ssh "
                                f"tunnel), or copy {path} to a machine with a display and run `rerun {path.name}` there")
    return path, viewer


def _web_arguments(args: argparse.Namespace) -> list[str]:
    """The viewer's flags for serving to a browser, the ports checked first."""
    for name in ("web_port", "port"):
        value = getattr(args, name)
        if not 0 <= value < 65536:
            raise InvalidInputError(f"--{name.replace('_', '-')} must lie in 0..65535, got {value}")
    for port in (args.web_port, args.port):
        _check_port_free(args.bind, port)
    return ["--web-viewer", "--web-viewer-port", str(args.web_port), "--port", str(args.port), "--bind", args.bind]


def _stop(proc) -> None:
    """End the viewer's process group: SIGTERM, then SIGKILL if it has not gone within 10 s."""
    import signal
    import subprocess

    posix = hasattr(os, "killpg")
    for sig in (signal.SIGTERM, signal.SIGKILL if posix else signal.SIGTERM):
        if posix:
            os.killpg(proc.pid, sig)
        else:
            proc.terminate()
        try:
            proc.wait(timeout=10)
            return
        except subprocess.TimeoutExpired:
            continue


def add_parser(sub) -> None:
    """The ``view`` command's flags."""
    view = sub.add_parser("view", help="open a recording (or a run folder) in the Rerun viewer")
    view.add_argument("path", help="a recording (.rrd) or a run folder holding recording.rrd")
    view.add_argument("--web", action="store_true",
                      help="serve the viewer to a browser over HTTP instead of opening a window (headless machines)")
    view.add_argument("--web-port", type=int, default=9090, help="HTTP port of the web viewer (default 9090)")
    view.add_argument("--port", type=int, default=9876, help="gRPC port the web viewer reads from (default 9876)")
    view.add_argument("--bind", default="127.0.0.1",
                      help="address the web viewer listens on (default 127.0.0.1, this machine only; 0.0.0.0 for "
                           "every interface)")
    view.set_defaults(func=cmd_view)
