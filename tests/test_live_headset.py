"""A real headset talking to HAIR: OpenXR's and Unity's conventions pinned by hand-made poses, OpenXR's
26 hand joints, and a WebSocket session answering every frame (schema-checked) with the estimate."""

import contextlib
import json
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from helpers import HEADSET_GOALS as GOALS
from helpers import headset_frames as _frames
from helpers import lsl_exchange, websocket_server
from scipy.spatial.transform import Rotation

from hair.errors import InvalidInputError
from hair.formats.trace import read_trace
from hair.human.headset import OPENXR_TO_21, Headset, hand_joints
from hair.live.session import LiveSession
from hair.types import Goal

pytestmark = pytest.mark.net


def _yaw_y(deg: float) -> list[float]:
    return Rotation.from_euler("y", deg, degrees=True).as_quat().tolist()  # x, y, z, w


def test_openxr_and_unity_poses_land_in_the_cells_frame():
    xr, unity = Headset("openxr"), Headset("unity")
    np.testing.assert_allclose(xr.point([1.0, 1.6, -2.0]), [2.0, -1.0, 1.6])  # 2 m ahead (-z), 1 m right (+x)
    np.testing.assert_allclose(unity.point([1.0, 1.6, 2.0]), [2.0, -1.0, 1.6])  # 2 m ahead (+z), 1 m right
    np.testing.assert_allclose(xr.rotation([0, 0, 0, 1])[:, 0], [1, 0, 0], atol=1e-12)  # looks ahead
    np.testing.assert_allclose(xr.rotation(_yaw_y(90))[:, 0], [0, 1, 0], atol=1e-12)  # +90 about +y: left
    np.testing.assert_allclose(unity.rotation(_yaw_y(90))[:, 0], [0, -1, 0], atol=1e-12)  # Unity's +90: right
    r = xr.rotation(Rotation.from_euler("x", -30, degrees=True).as_quat())  # pitched 30 degrees down
    np.testing.assert_allclose(r[:, 0], [np.cos(np.radians(30)), 0, -np.sin(np.radians(30))], atol=1e-12)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0) and np.linalg.det(unity.rotation(_yaw_y(20))) == pytest.approx(1.0)
    T = np.eye(4)
    T[:3, 3] = (0.5, 0.0, -0.1)  # the calibration: the headset's space 0.5 m behind the cell's origin
    np.testing.assert_allclose(Headset("openxr", T).point([0, 1.6, 0]), [0.5, 0.0, 1.5])
    with pytest.raises(InvalidInputError, match="frame must be one of"):
        Headset("steamvr")
    with pytest.raises(InvalidInputError, match="must be a rotation"):
        Headset("cell", np.diag([1.0, 1.0, -1.0, 1.0]))


def test_openxrs_26_hand_joints_become_the_21_keypoints():
    joints = np.arange(26 * 3, dtype=float).reshape(26, 3)
    kp = hand_joints(joints)
    assert kp.shape == (21, 3)
    np.testing.assert_array_equal(kp[0], joints[1])  # the wrist (OpenXR's 0 is the palm)
    np.testing.assert_array_equal(kp[5], joints[7])  # the index MCP is OpenXR's index proximal joint
    np.testing.assert_array_equal(kp[8], joints[10])  # the index tip
    np.testing.assert_array_equal(kp[20], joints[25])  # the little fingertip
    assert 0 not in OPENXR_TO_21 and 6 not in OPENXR_TO_21  # no palm, no metacarpals
    with pytest.raises(InvalidInputError, match="26 OpenXR joints, 25 WebXR joints or 21 keypoints"):
        hand_joints(np.zeros((24, 3)))








def test_a_session_estimates_an_openxr_reach_and_names_bad_frames():
    session = LiveSession(GOALS, frame="openxr")
    answers = [session.handle(f) for f in _frames(np.array(GOALS[1].position))]
    assert answers[-1]["state"] == "sphere" and set(answers[-1]["probs"]) == {"cube", "sphere", "unknown", "irrational"}
    assert answers[-1]["actions"]["right"]["label"] in ("open", "pre_grasp", "grasp", "point", "stop", "unknown")
    bad = session.handle(json.dumps({"t": 2.0, "head": {"position": [0, 1.5], "orientation": [0, 0, 0, 1]}}))
    assert "head/position" in bad["error"]
    assert "not a JSON frame" in session.handle("{")["error"]
    late = session.handle(json.dumps({"t": 0.5, "head": {"position": [0, 1.5, 0], "orientation": [0, 0, 0, 1]}}))
    assert "must be finite and not go back" in late["error"]


def test_a_websocket_connection_is_answered_frame_by_frame():
    pytest.importorskip("websockets")
    from websockets.sync.client import connect

    with websocket_server(lambda: LiveSession(GOALS)) as port, connect(f"ws://127.0.0.1:{port}") as ws:
        answers = []
        for frame in _frames(np.array(GOALS[0].position)):
            ws.send(frame)
            answers.append(json.loads(ws.recv(timeout=5)))
    assert len(answers) == 90 and answers[-1]["state"] == "cube" and answers[-1]["robot"] is None


def test_the_live_command_checks_its_options_before_listening(tmp_path, capsys):
    from hair.cli import main

    goals = tmp_path / "goals.json"
    goals.write_text(json.dumps({"goals": [{"id": "cube", "position": [0.5, 0.0, 0.85]}]}))
    assert main(["live", "--goals", str(goals), "--websocket", "localhost:port"]) == 2
    assert "--websocket takes HOST:PORT" in capsys.readouterr().err
    assert main(["live", "--goals", str(goals), "--calibration", str(goals)]) == 2
    assert "needs T_cell_from_headset" in capsys.readouterr().err




@pytest.mark.slow
def test_a_lab_streaming_layer_stream_is_answered_on_its_estimate_outlet():
    frames = _frames(np.array(GOALS[1].position))
    done, answers = lsl_exchange("hmd-test", lambda: LiveSession(GOALS), frames)
    assert done == len(frames) and len(answers) >= len(frames) - 2  # the first may pass before the inlet
    assert answers[-1]["state"] == "sphere"


def test_with_a_robot_every_answer_carries_its_intent_the_goal_hologram_and_ghost():
    """The live cell's arm plans on the estimate (yield): it works at a goal the worker is not heading
    for, and the answer says which, where its hologram hovers, and the ghost's trajectory ahead."""
    from hair.live.intent import RobotIntent
    from hair.robot.supervisor import RobotConfig

    goals = [Goal("cube", [0.5, 0.0, 0.85]), Goal("sphere", [0.35, -0.35, 0.85]), Goal("cylinder", [0.35, 0.35, 0.85])]
    T = np.eye(4)
    T[:3, 3] = (0.9, 0.0, 0.75)  # the arm's base across the table from the worker
    session = LiveSession(goals, frame="openxr", robot=RobotIntent(goals, RobotConfig(behaviour="yield"), T))
    answers = [session.handle(f) for f in _frames(np.array(goals[1].position))]
    from helpers import output_validator as _output_validator

    assert all(_output_validator().is_valid(a) for a in answers)  # the answer's documented schema
    intent = answers[-1]["robot"]
    assert answers[-1]["state"] == "sphere"
    assert intent["goal"] in ("cube", "cylinder") and intent["mode"] in ("moving", "dwelling")
    np.testing.assert_allclose(intent["hologram"], np.array(goals[[g.id for g in goals].index(intent["goal"])].position)
                               + [0, 0, 0.1], atol=1e-4)
    ghost = intent["ghost"]
    assert len(ghost["t"]) == len(ghost["q"]) == len(ghost["tool"]) == 6 and len(ghost["q"][0]) == 6
    assert any(a["robot"]["goal"] is not None for a in answers[:30])  # it set off early


def test_a_recorded_session_replays_as_a_trace_with_the_same_estimate(tmp_path):
    from hair.estimation import GoalEstimator
    from hair.estimation.reader import HmdReader
    from hair.formats.trace import read_goals, read_trace

    session = LiveSession(GOALS, frame="openxr", hands=("right",), record=str(tmp_path / "s1"))
    answers = [session.handle(f) for f in _frames(np.array(GOALS[1].position))]
    assert session.close() == str(tmp_path / "s1")
    trace = read_trace(tmp_path / "s1" / "trace.csv")
    assert len(trace) == len(answers) and trace[0].keypoints is not None  # the hand joints, in the cell's frame
    reader = HmdReader(GoalEstimator(read_goals(tmp_path / "s1" / "goals.json")), False, ("right",))
    replayed = [reader.update(o).estimate for o in trace]
    assert [e.state for e in replayed] == [a["state"] for a in answers]  # written to 6 decimals: the same states
    from hair.record.plot import read_series

    probs = read_series(tmp_path / "s1" / "recording.rrd", "estimate/probability")  # and the Rerun recording
    assert set(probs) == {*(g.id for g in GOALS), "unknown", "irrational"}
    np.testing.assert_allclose(probs[GOALS[1].id].values[-1], answers[-1]["probs"][GOALS[1].id], atol=1e-6)
    assert len(probs[GOALS[1].id].values) == len(answers)


@pytest.mark.slow
def test_faults_two_senders_a_burst_a_dropped_connection_and_bad_values(tmp_path):
    """Two senders at once are two sessions; a burst of 1,000 frames is answered frame by frame; a sender
    that drops mid-stream leaves its session recorded and the next connection starts afresh; NaN values
    and a wrong joint count are error frames naming the field, and the stream goes on."""
    pytest.importorskip("websockets")
    from websockets.sync.client import connect

    count = [0]

    def make() -> LiveSession:
        count[0] += 1
        return LiveSession(GOALS, record=tmp_path / f"s{count[0]}")

    server = contextlib.ExitStack()
    url = f"ws://127.0.0.1:{server.enter_context(websocket_server(make))}"
    frames = {k: _frames(np.array(GOALS[k].position)) for k in (0, 1)}
    with connect(url) as a, connect(url) as b:  # two senders at once, interleaved
        for fa, fb in zip(frames[0], frames[1]):
            a.send(fa)
            b.send(fb)
            last_a, last_b = json.loads(a.recv(timeout=5)), json.loads(b.recv(timeout=5))
    assert (last_a["state"], last_b["state"]) == ("cube", "sphere")
    with connect(url) as c:  # a burst: 1,000 frames sent before any answer is read
        burst = [json.loads(f) for f in frames[1]] * 12
        for k, frame in enumerate(burst[:1000]):
            c.send(json.dumps({**frame, "t": k / 90}))
        answers = [json.loads(c.recv(timeout=10)) for _ in range(1000)]
    assert len(answers) == 1000 and not any("error" in x for x in answers)
    with connect(url) as d:  # drops mid-stream
        for f in frames[0][:30]:
            d.send(f)
            d.recv(timeout=5)
    with connect(url) as e:
        bad = json.loads(frames[0][0])
        bad["head"]["position"] = [float("nan"), 0.0, 1.5]
        e.send(json.dumps(bad))
        assert "head" in json.loads(e.recv(timeout=5))["error"]
        few = json.loads(frames[0][1])
        few["hands"]["right"]["joints"] = few["hands"]["right"]["joints"] + [few["hands"]["right"]["joints"][0]]  # 22
        e.send(json.dumps(few))
        assert "hands/right/joints" in json.loads(e.recv(timeout=5))["error"]
        e.send(frames[0][2])
        assert "error" not in json.loads(e.recv(timeout=5))  # the stream goes on
    server.close()
    traces = sorted(tmp_path.glob("s*/trace.csv"))
    # the dropped session is kept too; the bad frames are answered with errors and not recorded
    assert sorted(len(read_trace(t)) for t in traces) == [1, 30, 90, 90, 1000]


@pytest.mark.slow
def test_sigterm_closes_the_recording_of_a_session_still_connected(tmp_path):
    """A server ended by SIGTERM (a scheduler, ``kill``) while a headset is still connected writes that
    session's trace, goals and Rerun recording, every frame it answered in them."""
    import signal
    import socket
    import subprocess
    import sys

    pytest.importorskip("websockets")
    from websockets.sync.client import connect

    from hair.record.plot import read_series

    goals = tmp_path / "goals.json"
    goals.write_text(json.dumps({"goals": [{"id": g.id, "position": list(g.position)} for g in GOALS]}))
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    hair = str(Path(sys.executable).parent / "hair")
    server = subprocess.Popen([hair, "live", "--goals", str(goals), "--websocket", f"127.0.0.1:{port}",
                               "--record", str(tmp_path / "rec"), "--hands", "right"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        with contextlib.ExitStack() as stack:
            for _ in range(100):  # until it listens
                try:
                    ws = stack.enter_context(connect(f"ws://127.0.0.1:{port}"))
                    break
                except OSError:
                    time.sleep(0.1)
            frames = _frames(np.array(GOALS[1].position))[:40]
            for frame in frames:
                ws.send(frame)
                assert "error" not in json.loads(ws.recv(timeout=10))
            server.send_signal(signal.SIGTERM)
            from websockets.exceptions import ConnectionClosed

            with pytest.raises(ConnectionClosed) as closed:
                ws.recv(timeout=30)
            assert closed.value.rcvd is not None and closed.value.rcvd.code == 1001  # going away, not 1011
            server.wait(timeout=30)
            assert server.returncode == 130  # as Ctrl-C
    finally:
        if server.poll() is None:
            server.kill()
    session = tmp_path / "rec" / "session-1"
    assert len(read_trace(session / "trace.csv")) == len(frames), server.stderr.read()
    assert len(read_series(session / "recording.rrd", "estimate/probability")["unknown"].values) == len(frames)


@pytest.mark.slow
def test_an_lsl_stream_that_vanishes_is_said_and_the_session_goes_on_when_it_comes_back(tmp_path, capsys, monkeypatch):
    pylsl = pytest.importorskip("pylsl", reason="pylsl is the optional live extra (pip install -e '.[live]')")

    from hair.live import server as live_server
    from hair.live.server import LSL_TYPE, serve_lsl

    monkeypatch.setattr(live_server, "SILENT_S", 1.0)
    info = lambda: pylsl.StreamInfo("hmd-vanish", LSL_TYPE, 1, pylsl.IRREGULAR_RATE, "string", "hmd-vanish-1")
    outlet = pylsl.StreamOutlet(info())
    frames = _frames(np.array(GOALS[1].position))
    first, later = frames[:30], frames[30:35]
    done: dict = {}
    thread = threading.Thread(target=lambda: done.setdefault("n", serve_lsl(
        lambda: LiveSession(GOALS, record=str(tmp_path / "s")), "hmd-vanish", 10.0, samples=len(first) + len(later))),
        daemon=True)
    thread.start()
    assert outlet.wait_for_consumers(10), "the server's inlet did not connect"
    for frame in first:
        outlet.push_sample([frame])
        time.sleep(0.005)
    time.sleep(0.5)
    del outlet  # the sender vanishes
    time.sleep(2.5)
    assert "no frame from the LSL stream for 1 s" in capsys.readouterr().err
    outlet = pylsl.StreamOutlet(info())  # and comes back, the same source
    assert outlet.wait_for_consumers(15), "the server did not reconnect"
    for frame in later:
        outlet.push_sample([frame])
        time.sleep(0.005)
    thread.join(20)
    assert done.get("n") == len(first) + len(later)
    assert len(read_trace(tmp_path / "s" / "trace.csv")) == len(first) + len(later)  # the session kept them all


def test_a_long_session_keeps_only_its_last_processing_times(monkeypatch):
    """Memory flat over hours: a session keeps the last KEPT_TIMES frames' processing times, and says so."""
    from hair.live import session as live_session

    monkeypatch.setattr(live_session, "KEPT_TIMES", 4)
    session = LiveSession(GOALS)
    for k in range(10):
        session.processing_s.append(k / 1000)
    assert list(session.processing_s) == [0.006, 0.007, 0.008, 0.009]
    assert session.processing().startswith("10 frames; received to answer sent (of the last 4) 7.50 ms median")


def test_the_frame_check_gives_the_schemas_own_verdict():
    """The session's frame check takes a short way over the joints (a plain loop, not the compiled
    schema's per-point names); on frames right and wrong in every way a joint can be, it accepts and
    refuses exactly what the whole schema does."""
    import copy

    import fastjsonschema

    from hair.live.session import _fast_check, frame_schema

    whole, check = fastjsonschema.compile(frame_schema()), _fast_check()
    joints = np.round(np.random.default_rng(0).normal(0, 0.05, (26, 3)), 4).tolist()
    good = {"t": 1.0, "head": {"position": [0, 1.5, 0], "orientation": [0, 0, 0, 1]},
            "hands": {"right": {"joints": joints}, "left": None}}
    broken = [lambda f: f["hands"]["right"]["joints"][3].append(0.0),
              lambda f: f["hands"]["right"]["joints"][3].pop(),
              lambda f: f["hands"]["right"]["joints"].__setitem__(5, [0.1, "x", 0.2]),
              lambda f: f["hands"]["right"]["joints"].__setitem__(5, [0.1, True, 0.2]),
              lambda f: f["hands"]["right"]["joints"].__setitem__(5, [0.1, None, 0.2]),
              lambda f: f["hands"]["right"]["joints"].__setitem__(5, {"x": 1}),
              lambda f: f["hands"]["right"]["joints"].__setitem__(0, 7),
              lambda f: f["hands"]["right"].__setitem__("joints", f["hands"]["right"]["joints"][:20]),
              lambda f: f["hands"]["right"].__setitem__("joints", f["hands"]["right"]["joints"][:21]),
              lambda f: f["hands"].__setitem__("left", {"joints": [[1, 2, 3]] * 25}),
              lambda f: f["hands"].__setitem__("left", {"joints": [[1, 2, 3]] * 24 + [[1, 2]]}),
              lambda f: f["hands"].__setitem__("left", {"joints": [[1, 2, 3]] * 25, "extra": 1}),
              lambda f: f["hands"].pop("right"),
              lambda f: f["hands"].__setitem__("middle", None),
              lambda f: f.__setitem__("hands", []),
              lambda f: f["hands"]["right"]["joints"].__setitem__(2, (0.1, 0.2, 0.3)),
              lambda f: f.pop("hands"),
              lambda f: f["head"].__setitem__("position", [0, 1.5])]
    frames = [good]
    for change in broken:
        frame = copy.deepcopy(good)
        change(frame)
        frames.append(frame)

    def verdict(fn, frame) -> bool:
        try:
            fn(frame)
        except fastjsonschema.JsonSchemaException:
            return False
        return True

    verdicts = [verdict(check, f) for f in frames]
    assert verdicts == [verdict(whole, f) for f in frames]
    assert verdicts[0] and verdicts.count(False) >= 8  # both kinds are in the set
