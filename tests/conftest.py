"""Shared fixtures: the paper's three goals and scripted hand/head traces."""

from __future__ import annotations

import contextlib

import numpy as np
import pytest

from hair.types import Goal, Observation

HEAD = np.array([0.0, 0.0, 1.5])


def arc_goals(n: int = 3, radius: float = 0.5, spread_deg: float = 60.0, z: float = 0.85) -> list[Goal]:
    """Goals on an arc in front of a worker at the origin facing +x, left (+y) to right."""
    names = ["cylinder", "cube", "sphere"] if n == 3 else [f"g{i}" for i in range(n)]
    angles = np.radians(np.linspace(spread_deg, -spread_deg, n)) if n > 1 else np.zeros(1)
    return [Goal(name, [radius * np.cos(a), radius * np.sin(a), z]) for name, a in zip(names, angles)]


def reach(start, end, duration: float, t0: float = 0.0, rate: float = 60.0, head=HEAD, look=None):
    """Minimum-jerk straight reach, the gaze on ``look`` (default: the end point)."""
    start, end = np.asarray(start, float), np.asarray(end, float)
    look = end if look is None else np.asarray(look, float)
    gaze = (look - head) / np.linalg.norm(look - head)
    n = round(duration * rate)
    out = []
    for k in range(1, n + 1):
        s = k / n
        p = start + (end - start) * (10 * s**3 - 15 * s**4 + 6 * s**5)
        out.append(Observation(t0 + k / rate, p, head, gaze))
    return out


@pytest.fixture
def goals() -> list[Goal]:
    return arc_goals()


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


def _default_sigint() -> None:
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)


def popen(*args, **kwargs):
    """subprocess.Popen for a child the test may Ctrl-C: a process started in the background of a
    non-interactive shell (e.g. ``.ci/run &``) inherits SIGINT ignored, and Python then never raises
    KeyboardInterrupt; the child gets the default a terminal would give it."""
    import subprocess

    # The tests start no threads before a child is forked, so preexec_fn is safe here.
    return subprocess.Popen(*args, preexec_fn=_default_sigint, **kwargs)  # noqa: PLW1509


def free_port() -> int:
    """A TCP port nothing listens on (this moment)."""
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def rerun_server(save):
    """A viewer-less Rerun server (``rerun --port P --save FILE``) that writes what it receives to ``save``;
    yields its port and stops it (Ctrl-C, so it writes the file) on leaving."""
    import os
    import shutil
    import signal
    import subprocess
    import sys
    import time

    rerun_cli = shutil.which("rerun", path=os.path.dirname(sys.executable)) or shutil.which("rerun")
    assert rerun_cli, "the rerun CLI comes with rerun-sdk"
    port = free_port()
    server = popen([rerun_cli, "--port", str(port), "--save", str(save)], stdout=subprocess.PIPE,
                   stderr=subprocess.STDOUT, text=True)
    try:
        deadline, log = time.time() + 30, ""
        while "Listening for gRPC" not in log and time.time() < deadline:
            log += server.stdout.readline()
        assert "Listening for gRPC" in log, log
        yield port
    finally:
        server.send_signal(signal.SIGINT)
        server.communicate(timeout=30)
