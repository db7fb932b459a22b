"""A robot bridge on a connection of its own (ws://HOST:PORT/arm): the guarded real arm's measured state
kept for the headset's frames, the layer's word sent back, and a stop while the bridge is silent."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest
from helpers import GUARD_BASE as BASE
from helpers import GUARD_GOALS as GOALS
from helpers import guard_frame as _frame
from helpers import websocket_server

from hair.errors import InvalidInputError
from hair.live.arm_feed import ArmFeed
from hair.live.intent import RobotIntent
from hair.live.session import LiveSession
from hair.robot.safety import SafetyConfig
from hair.robot.supervisor import RobotConfig
from hair.robot.ur5 import HOME_QPOS

HOME = {"q": list(HOME_QPOS), "dq": [0.0] * 6}
REST = np.array([0.15, -0.2, 0.95])


def _guarded(feed: ArmFeed) -> LiveSession:
    robot = RobotIntent(GOALS, RobotConfig(behaviour="yield", safety=SafetyConfig(mode="stop")), BASE, guard=True,
                        rate_hz=60.0)
    return LiveSession(GOALS, frame="cell", robot=robot, arm_feed=feed)


def test_a_feed_keeps_the_latest_good_state_while_it_is_fresh_and_names_a_bad_one():
    now = [0.0]
    feed = ArmFeed(max_age_s=0.1, clock=lambda: now[0])
    assert feed.latest() is None
    assert feed.put(json.dumps(HOME)) == {"robot": None, "age_s": None, "command": None}  # no answer yet: hold
    assert feed.latest() == HOME
    assert "arm/dq" in feed.put(json.dumps({"q": HOME["q"], "dq": [0.0] * 5}))["error"]
    assert "must hold q and dq" in feed.put(json.dumps({"q": HOME["q"]}))["error"]
    assert "not a JSON arm state" in feed.put("{")["error"]
    assert "arm/q" in feed.put(json.dumps({"arm": {"q": [float("nan")] * 6, "dq": [0.0] * 6}}))["error"]
    assert feed.latest() == HOME and feed.received == 1  # the bad ones changed nothing
    now[0] = 0.15
    assert feed.latest() is None  # older than max_age_s: no state
    with pytest.raises(InvalidInputError, match="an arm feed needs a robot that guards a real arm"):
        LiveSession(GOALS, arm_feed=feed)
    with pytest.raises(InvalidInputError, match="max_age_s must be > 0"):
        ArmFeed(max_age_s=0.0)


@pytest.mark.net
def test_a_bridge_on_its_own_connection_guards_the_headsets_frames_and_hears_the_layers_word():
    """Real WebSocket connections on loopback: the headset's frames carry no arm; the bridge's states on
    /arm are what the layer guards from (measured, not stopped), each bridge message is answered by the
    latest answer's robot object; when the bridge falls silent the next frames hold a protective stop
    (the state is missing), and once it sends again the arm is guarded from it again."""
    pytest.importorskip("websockets")
    from websockets.sync.client import connect

    feed = ArmFeed(max_age_s=0.1)
    with websocket_server(lambda: _guarded(feed), arm_feed=feed) as port, \
            connect(f"ws://127.0.0.1:{port}/arm") as bridge, connect(f"ws://127.0.0.1:{port}") as headset:
        def step(k: int, fed: bool) -> dict:
            if fed:
                bridge.send(json.dumps(HOME))
                reply = json.loads(bridge.recv(timeout=60))
                assert "error" not in reply
            headset.send(_frame(k / 60, REST, None))
            return json.loads(headset.recv(timeout=60))

        fed = [step(k, True) for k in range(10)]
        bridge.send(json.dumps(HOME))
        reply = json.loads(bridge.recv(timeout=60))
        time.sleep(0.2)  # the bridge silent for longer than max_age_s
        silent = [step(k, False) for k in range(10, 15)]
        back = [step(k, True) for k in range(15, 25)]
    assert all(a["robot"]["safety"]["arm_state"] == "measured" and not a["robot"]["safety"]["stopped"] for a in fed)
    assert reply["robot"]["safety"] == fed[-1]["robot"]["safety"] and 0.0 <= reply["age_s"] < 5.0
    assert len(reply["command"]["q"]) == len(reply["command"]["dq"]) == 6 and reply["command"]["t"] >= fed[-1]["t"]
    assert all(a["robot"]["safety"]["arm_state"] == "missing" and a["robot"]["safety"]["stopped"] for a in silent)
    assert back[-1]["robot"]["safety"]["arm_state"] == "measured" and not back[-1]["robot"]["safety"]["stopped"]


@pytest.mark.net
def test_a_bridge_is_refused_where_no_real_arm_is_guarded():
    pytest.importorskip("websockets")
    from websockets.sync.client import connect

    with websocket_server(lambda: LiveSession(GOALS)) as port, connect(f"ws://127.0.0.1:{port}/arm") as bridge:
        bridge.send(json.dumps(HOME))
        assert "guards no real arm" in json.loads(bridge.recv(timeout=60))["error"]


@pytest.mark.slow
@pytest.mark.net
def test_hair_live_bridge_and_send_are_the_robot_and_the_headset_of_a_real_cell(tmp_path, capsys):
    """Two programs, as in a real cell: ``hair live send`` the headset (frames without the arm) and
    ``hair live bridge`` the robot (a run's arm.csv on /arm), at the same time; the headset's answers are
    guarded from the bridge's states, and the bridge prints what it heard."""
    pytest.importorskip("websockets")
    import threading

    from hair.cli import main
    from hair.formats.arm_states import write_arm_states
    from hair.live.send import send_websocket
    from hair.types import Observation

    states = [(k / 100, np.array(HOME_QPOS), np.zeros(6)) for k in range(150)]  # 1.5 s at 100 Hz
    write_arm_states(tmp_path / "arm.csv", states)
    head, gaze = np.array([0.0, 0.0, 1.5]), np.array(GOALS[0].position) - np.array([0.0, 0.0, 1.5])
    joints = REST + np.linspace(0.0, 0.08, 21)[:, None] * np.array([1.0, 0.0, 0.0])
    frames = [Observation(0.3 + k / 60, REST, head, gaze, joints) for k in range(50)]  # from 0.3 s on
    feed = ArmFeed(max_age_s=0.1)
    with websocket_server(lambda: _guarded(feed), arm_feed=feed) as port:
        bridge = threading.Thread(target=main, args=(["live", "bridge", str(tmp_path), "--websocket", f"127.0.0.1:{port}"],))
        bridge.start()
        time.sleep(0.3)
        answers, _latency = send_websocket(f"ws://127.0.0.1:{port}", frames)
        bridge.join(10)
    words = [a["robot"]["safety"] for a in answers]
    assert sum(w["arm_state"] == "measured" for w in words) >= 40 and not words[-1]["stopped"]
    out = capsys.readouterr().out
    assert "sent 150 arm states, 0 answered with an error" in out and "the safety layer (stop) said stopped on" in out
    assert main(["live", "bridge", str(tmp_path / "none"), "--websocket", "127.0.0.1:1"]) == 2
    assert "cannot read the arm states" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.net
def test_over_lab_streaming_layer_the_bridges_stream_name_arm_feeds_the_guarded_session():
    """Real LSL outlets and inlets: the headset's frames (no arm) on ``NAME``, the bridge's 12-channel
    states on ``NAME-arm`` (type HAIR-arm) at 100 Hz; the answers on ``NAME-estimate`` are guarded from
    the bridge's states."""
    pylsl = pytest.importorskip("pylsl", reason="pylsl is the optional live extra (pip install -e '.[live]')")
    import threading

    from hair.live.arm_feed import LSL_ARM_TYPE
    from hair.live.server import LSL_TYPE, serve_lsl

    name = "hmd-feed-test"
    hmd = pylsl.StreamOutlet(pylsl.StreamInfo(name, LSL_TYPE, 1, pylsl.IRREGULAR_RATE, "string", f"{name}-1"))
    arm = pylsl.StreamOutlet(pylsl.StreamInfo(f"{name}-arm", LSL_ARM_TYPE, 12, 100.0, "float32", f"{name}-arm-1"))
    stop = threading.Event()

    def robot() -> None:
        while not stop.is_set():
            arm.push_sample([*HOME_QPOS, *([0.0] * 6)])
            time.sleep(0.01)

    feed, frames, done = ArmFeed(max_age_s=0.1), 60, {}
    threading.Thread(target=robot, daemon=True).start()
    server = threading.Thread(target=lambda: done.setdefault("n", serve_lsl(lambda: _guarded(feed), name, 10.0, samples=frames,
                                                                            arm_feed=feed)), daemon=True)
    server.start()
    found = pylsl.resolve_byprop("name", f"{name}-estimate", timeout=10)
    assert found, "the estimate outlet did not appear"
    inlet = pylsl.StreamInlet(found[0])
    inlet.open_stream(timeout=5)
    assert hmd.wait_for_consumers(5), "the server's inlet did not connect"
    for _ in range(100):  # the server's arm inlet found and fed
        if feed.latest() is not None:
            break
        time.sleep(0.05)
    answers = []
    for k in range(frames):
        hmd.push_sample([_frame(k / 60, REST, None)])
        sample, _ = inlet.pull_sample(timeout=3.0)
        if sample:
            answers.append(json.loads(sample[0]))
    stop.set()
    server.join(10)
    words = [a["robot"]["safety"] for a in answers]
    assert done.get("n") == frames and len(words) >= frames - 2
    assert sum(w["arm_state"] == "measured" for w in words) >= len(words) - 3 and not words[-1]["stopped"]


def test_the_bridge_is_told_the_plans_setpoint_now_and_none_once_the_headset_is_silent():
    """The bridge's reply carries the plan's joint state at the headset's time carried on by the server's
    clock (what the controller servos to), and no command once the latest answer is older than
    command_max_age_s."""
    now = [0.0]
    feed = ArmFeed(clock=lambda: now[0], command_max_age_s=0.25)
    session = _guarded(feed)
    for k in range(30):  # half a second of frames, the arm set off for a goal (yield)
        now[0] = k / 60
        feed.put(json.dumps(HOME))
        session.handle(_frame(k / 60, REST, None))
    now[0] = 29 / 60 + 0.1
    reply = feed.put(json.dumps(HOME))
    plan = session.robot.schedule.state(29 / 60 + 0.1)
    assert reply["command"]["t"] == pytest.approx(29 / 60 + 0.1, abs=1e-4)
    np.testing.assert_allclose(reply["command"]["q"], plan.q, atol=1e-6)
    np.testing.assert_allclose(reply["command"]["dq"], plan.dq, atol=1e-6)
    assert np.abs(plan.q - np.array(HOME_QPOS)).max() > 1e-3  # the plan has moved off home
    now[0] += 0.3  # the headset silent for longer than command_max_age_s
    assert feed.put(json.dumps(HOME))["command"] is None
