"""Helpers the tests share: traces, goals, frames, servers and subprocesses (never imported from a test module)."""

from __future__ import annotations

import asyncio
import contextlib
import json
import threading
import time

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from hair.live.send import frame_of
from hair.robot.planning import JointLimits, JointState, plan_move
from hair.robot.ur5 import HOME_QPOS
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


HEADSET_GOALS = [Goal("cube", [0.5, 0.0, 0.85]), Goal("sphere", [0.25, -0.43, 0.85])]


def headset_frames(goal: np.ndarray) -> list[str]:
    """An OpenXR app's frames of a reach to ``goal`` (cell frame), looking at it, at 60 Hz."""
    to_xr = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]])  # the cell's axes into OpenXR's
    head = np.array([0.0, 0.0, 1.5])
    d = goal - head
    yaw, pitch = np.arctan2(d[1], d[0]), np.arctan2(-d[2], np.hypot(d[0], d[1]))
    quat = Rotation.from_euler("YX", [yaw, -pitch]).as_quat().tolist()  # yaw about +y, then pitch down
    rest = np.array([0.15, -0.2, 0.95])
    out = []
    for k in range(90):
        s = min(k / 60, 1.0)
        s = s ** 3 * (10 - 15 * s + 6 * s * s)
        palm = rest + s * (goal + [0, 0, 0.05] - rest)
        joints = (to_xr @ (palm + 0.01 * np.random.default_rng(k).normal(size=(21, 3))).T).T
        out.append(json.dumps({"t": k / 60, "head": {"position": (to_xr @ head).tolist(), "orientation": quat},
                               "hands": {"right": {"joints": joints.tolist()}, "left": None}}))
    return out


@contextlib.contextmanager
def websocket_server(make, arm_feed=None):
    """``hair live``'s WebSocket server on a free loopback port in a thread, sessions from ``make`` (a robot
    bridge on /arm feeding ``arm_feed``); yields the port, and stops the server (and checks its thread
    ended) on leaving."""
    from hair.live.server import _websocket

    port, ready, holder = [], threading.Event(), {}

    def run() -> None:
        loop = asyncio.new_event_loop()
        asyncio.set_event_loop(loop)
        holder["loop"], holder["stop"] = loop, loop.create_future()
        loop.run_until_complete(_websocket(make, "127.0.0.1", 0, lambda p: (port.append(p), ready.set()), holder["stop"],
                                           arm_feed))

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    assert ready.wait(10)
    try:
        yield port[0]
    finally:
        holder["loop"].call_soon_threadsafe(holder["stop"].set_result, None)
        thread.join(5)
    assert not thread.is_alive()


def lsl_exchange(name: str, make, frames: list[str], pause_s: float = 0.0) -> tuple[int | None, list[dict]]:
    """``hair live --lsl NAME``'s server in a thread, sessions from ``make``, sent ``frames`` on a real LSL
    outlet (``pause_s`` after each answer); (the frames it answered, the answers read)."""
    pylsl = pytest.importorskip("pylsl", reason="pylsl is the optional live extra (pip install -e '.[live]')")
    from hair.live.server import LSL_TYPE, serve_lsl

    outlet = pylsl.StreamOutlet(pylsl.StreamInfo(name, LSL_TYPE, 1, pylsl.IRREGULAR_RATE, "string", f"{name}-1"))
    done: dict = {}
    thread = threading.Thread(target=lambda: done.setdefault("n", serve_lsl(make, name, 10.0, samples=len(frames))),
                              daemon=True)
    thread.start()
    found = pylsl.resolve_byprop("name", f"{name}-estimate", timeout=10)
    assert found, "the estimate outlet did not appear"
    inlet = pylsl.StreamInlet(found[0])
    inlet.open_stream(timeout=5)
    assert outlet.wait_for_consumers(5), "the server's inlet did not connect"
    answers = []
    for frame in frames:
        outlet.push_sample([frame])
        sample, _ = inlet.pull_sample(timeout=3.0)
        if sample:
            answers.append(json.loads(sample[0]))
        time.sleep(pause_s)
    thread.join(10)
    return done.get("n"), answers


GUARD_GOALS = [Goal("cube", [0.5, 0.0, 0.85]), Goal("sphere", [0.35, -0.35, 0.85]), Goal("cylinder", [0.35, 0.35, 0.85])]


GUARD_BASE = np.eye(4)
GUARD_BASE[:3, 3] = (0.9, 0.0, 0.75)  # the arm's base across the table from the worker


def guard_frame(t: float, hand: np.ndarray, arm: tuple[np.ndarray, np.ndarray] | None) -> str:
    """A frame in the cell's frame: the head looking at the cube, the right hand's 21 joints about ``hand``,
    and the arm's measured state (None: not sent)."""
    joints = hand + np.linspace(0.0, 0.08, 21)[:, None] * np.array([1.0, 0.0, 0.0])
    obs = Observation(t, hand, HEAD, np.array(GUARD_GOALS[0].position) - HEAD, joints)
    frame = frame_of(obs)
    if arm is not None:
        frame["arm"] = {"q": np.asarray(arm[0]).tolist(), "dq": np.asarray(arm[1]).tolist()}
    return json.dumps(frame)


def output_validator():
    from importlib import resources

    import jsonschema

    return jsonschema.Draft202012Validator(json.loads(
        resources.files("hair").joinpath("schemas/output_frame.schema.json").read_text()))


# The safety layer's bench: the arm mounted on the far side of the table, facing the worker.
MOUNT = np.eye(4)
MOUNT[:3, :3] = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
MOUNT[:3, 3] = (1.25, 0.0, 0.75)
SAFETY_HEAD, SAFETY_FORWARD = np.array([-0.3, 0.0, 1.55]), np.array([0.8, 0.0, -0.6])  # well back: the hands decide


def hand_keypoints(x: float, y: float = -0.1, z: float = 0.9) -> np.ndarray:
    """21 keypoints of a flat hand around (x, y, z), fingers along +x."""
    kp = np.zeros((21, 3))
    kp[:, 0] = np.linspace(x - 0.05, x + 0.05, 21)
    kp[:, 1], kp[:, 2] = y, z
    return kp



def moving_arm() -> tuple[JointState, np.ndarray]:
    """The arm half way through a fast move, and where it will be one HMD period later."""
    move = plan_move(JointState.at_rest(np.array(HOME_QPOS)), np.array(HOME_QPOS) + [1.2, 0.3, -0.4, 0.2, 0.0, 0.0], JointLimits())
    t = 0.5 * move.duration
    return move.at(t), move.at(t + 1 / 60).q


def write_reach_session(folder, goals: list[Goal], n: int, rate: float = 30.0, seed: int = 0):
    """A session folder (trace.csv, goals.json, reaches.csv) of ``n`` straight reaches from a rest point to
    the goals in a seeded order, each back to rest after a pause, the gaze on the goal half of the time."""
    from pathlib import Path

    from hair.formats.trace import LabelledReach, write_goals, write_reaches, write_trace

    rng = np.random.default_rng(seed)
    rest = np.array([0.15, -0.2, 0.95])
    obs, labels, t = [], [], 0.0
    for k in range(n):
        goal = goals[int(rng.integers(len(goals)))]
        look = goal.position if k % 2 == 0 else goal.position + [0.0, 0.0, -0.6]  # half the reaches: eyes away
        out = reach(rest, goal.position, 0.9, t0=t, rate=rate, look=look)
        labels.append(LabelledReach(out[0].t, out[-1].t, goal.id))
        back = reach(goal.position, rest, 0.9, t0=out[-1].t + 0.4, rate=rate)
        obs += out + back
        t = back[-1].t + 0.4
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    write_trace(folder / "trace.csv", obs)
    write_goals(folder / "goals.json", goals)
    write_reaches(folder / "reaches.csv", labels)
    return folder
