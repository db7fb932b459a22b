"""The WebXR headset client (hair/live/webxr): its frames, built by the real client module under Node from
XRHand-like joints, answered by a real ``hair live`` WebSocket server with the answer in the headset's
own frame; and the answer's positions mapped back exactly."""

import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from helpers import websocket_server

from hair.human.headset import Headset, answer_to_headset, hand_joints
from hair.live.session import LiveSession
from hair.types import Goal

pytestmark = pytest.mark.net

ROOT = Path(__file__).resolve().parents[1]
GOALS = [Goal("cube", [0.5, 0.0, 0.85]), Goal("sphere", [0.35, -0.35, 0.85]), Goal("cylinder", [0.35, 0.35, 0.85])]


def _node() -> str:
    node = shutil.which("node")
    if node is None:
        pytest.skip("Node.js is not installed: the WebXR client's module runs in a browser or Node")
    probe = subprocess.run([node, "--experimental-websocket", "-e", "process.exit(typeof WebSocket === 'function' ? 0 : 1)"],
                           check=False, capture_output=True)
    if probe.returncode != 0:
        pytest.skip("this Node.js has no WebSocket client (Node 20.10 or later has it)")
    return node


def _drive(script: str, goal: np.ndarray) -> dict:
    """A tests/webxr driver (Node, the real WebSocket) reaching to ``goal`` (the headset's space) against a
    ``hair live`` session whose arm yields, answers in the headset's frame; its last output line."""
    pytest.importorskip("websockets")
    node = _node()
    from hair.live.intent import RobotIntent
    from hair.robot.supervisor import RobotConfig

    base = np.eye(4)
    base[:3, 3] = (0.9, 0.0, 0.75)
    make = lambda: LiveSession(GOALS, frame="openxr", robot=RobotIntent(GOALS, RobotConfig(behaviour="yield"), base),
                               answer="headset")
    with websocket_server(make) as port:
        run = subprocess.run([node, "--experimental-websocket", "--no-warnings", str(ROOT / "tests/webxr" / script),
                              f"ws://127.0.0.1:{port}", *map(str, goal)], check=False, capture_output=True, text=True,
                             timeout=60)
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout.strip().splitlines()[-1])


def test_webxrs_25_joints_are_openxrs_without_the_palm():
    joints = np.arange(26 * 3, dtype=float).reshape(26, 3)
    np.testing.assert_array_equal(hand_joints(joints[1:]), hand_joints(joints))


def test_answers_in_the_headsets_frame_map_back_to_the_cells():
    T = np.eye(4)
    T[:3, :3] = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    T[:3, 3] = (0.4, -0.2, 0.1)
    for frame in ("openxr", "unity"):
        headset = Headset(frame, T)
        p, d = np.array([0.3, -0.1, 1.2]), np.array([0.6, 0.0, -0.8])
        np.testing.assert_allclose(headset.point(headset.to_headset(p)), p, atol=1e-12)
        np.testing.assert_allclose(headset.direction(headset.direction_to_headset(d)), d, atol=1e-12)
        answer = {"actions": {"right": {"label": "point", "ray": [p.tolist(), d.tolist()]}},
                  "robot": {"hologram": p.tolist(), "ghost": {"t": [0.0], "q": [[0.0] * 6], "tool": [p.tolist()]}}}
        out = answer_to_headset(answer, headset)
        assert out["frame"] == frame
        np.testing.assert_allclose(headset.point(out["robot"]["hologram"]), p, atol=1e-4)
        np.testing.assert_allclose(headset.direction(out["actions"]["right"]["ray"][1]), d, atol=1e-4)


@pytest.mark.slow
def test_the_webxr_client_streams_a_reach_and_renders_the_answer_in_its_own_space():
    """Node runs hair/live/webxr/hair_client.mjs as the browser page does: 25 XRHand joints posed by
    ``fillPoses``, the viewer's pose, one frame in flight; ``hair live`` (robot yield, answers in the
    headset's frame) names the goal reached and the arm's hologram lies where the cell's is."""
    headset = Headset("openxr")
    goal_xr = headset.to_headset(GOALS[1].position)  # the sphere, in the headset's local-floor space
    got = _drive("reach.mjs", goal_xr)
    assert got["errors"] == 0 and got["dropped"] == 0 and got["answered"] == got["sent"] == 90
    last = got["last"]
    assert last["state"] == "sphere" and last["frame"] == "openxr"
    intent = last["robot"]
    assert intent["goal"] in ("cube", "cylinder")  # yield: the arm works elsewhere
    hover = np.array(GOALS[[g.id for g in GOALS].index(intent["goal"])].position) + [0, 0, 0.1]
    np.testing.assert_allclose(headset.point(intent["hologram"]), hover, atol=1e-4)  # back in the cell: its hover point
    np.testing.assert_allclose(intent["hologram"], headset.to_headset(hover), atol=1e-4)  # OpenXR: y up, -z forward
    assert set(got["goals"]) == {g.id for g in GOALS} and not got["later"]  # the goals in the first answer only
    for g in GOALS:  # in the headset's space, as everything the page draws
        np.testing.assert_allclose(headset.point(got["goals"][g.id]), g.position, atol=1e-4)
    white = [b for b in got["scene"]["boxes"] if b["color"][:3] == [1, 1, 1]]
    assert len(white) == 3 and max(white, key=lambda b: b["color"][3])["at"] == got["goals"]["sphere"]  # named: brighter
    green = [b for b in got["scene"]["boxes"] if b["color"][1] > 0.8 and b["color"][0] < 0.5]
    assert len(green) == 1 and np.allclose(green[0]["at"], intent["hologram"])
    assert got["scene"]["label"].startswith("sphere") and f"to {intent['goal']}" in got["scene"]["label"]


@pytest.mark.slow
def test_hair_live_client_serves_the_page_and_its_modules_as_javascript():
    import threading
    import urllib.request

    from hair.live.client import serve_client

    servers = []
    thread = threading.Thread(target=serve_client, kwargs={"port": 0, "ready": servers.append}, daemon=True)
    thread.start()
    for _ in range(200):
        if servers:
            break
        threading.Event().wait(0.02)
    httpd = servers[0]
    try:
        base = f"http://127.0.0.1:{httpd.server_address[1]}"
        with urllib.request.urlopen(f"{base}/") as page:
            assert "hair_client.mjs" in page.read().decode()
        for name in ("hair_client.mjs", "scene.mjs"):
            with urllib.request.urlopen(f"{base}/{name}") as module:
                assert module.headers["Content-Type"].startswith("text/javascript")
                assert b"export" in module.read()
    finally:
        httpd.shutdown()
    thread.join(5)
    assert not thread.is_alive()


def test_the_pages_two_point_calibration_puts_the_touched_origin_at_the_cells():
    """The page's calibration (two fingertip points in the headset's space) is one ``hair live
    --calibration`` reads: the first point becomes the cell's origin, the second lies on its +x axis."""
    node = _node()
    origin, along = [0.4, 0.72, -1.1], [0.9, 0.75, -1.4]  # on a table 0.72 m up, the x axis to the right and ahead
    run = subprocess.run([node, str(ROOT / "tests/webxr/calibrate.mjs"), *map(str, origin + along)], check=False,
                         capture_output=True, text=True, timeout=30)
    T = np.array(json.loads(run.stdout)["T_cell_from_headset"])
    headset = Headset("openxr", T)
    np.testing.assert_allclose(headset.point(origin), [0, 0, 0], atol=1e-4)
    b = headset.point(along)
    assert b[0] > 0.5 and abs(b[1]) < 1e-4 and b[2] == pytest.approx(0.03, abs=1e-4)  # on +x, 3 cm higher
    np.testing.assert_allclose(headset.direction([0, 1, 0]), [0, 0, 1], atol=1e-6)  # the headset's up is the cell's
    near = subprocess.run([node, str(ROOT / "tests/webxr/calibrate.mjs"), *map(str, origin + origin)], check=False,
                          capture_output=True, text=True, timeout=30)
    assert "at least 5 cm apart" in json.loads(near.stdout)["error"]


@pytest.mark.slow
def test_the_page_itself_streams_a_reach_shows_the_answer_and_calibrates_under_a_stand_in_browser():
    """index.html's own script with a stand-in DOM, WebXR session and WebGL (tests/webxr/page.mjs) and the
    real WebSocket: its status line ends on the goal reached (and the arm's mode), and two pinches give a
    calibration ``hair live --calibration`` reads (the page's drawing itself is not checked: no GPU here)."""
    goal_xr = Headset("openxr").to_headset(GOALS[1].position)
    got = _drive("page.mjs", goal_xr)
    assert got["shown"].startswith("sphere") and ("arm moving to" in got["shown"] or "arm dwelling" in got["shown"]), got
    answered, dropped = (int(w) for w in re.findall(r"(\d+) answered, (\d+) dropped", got["ended"])[0])
    assert answered >= 100 and answered + dropped == 120  # one frame in flight: the rest dropped, none queued
    T = np.array(json.loads(got["calibration"].split("\n", 1)[1])["T_cell_from_headset"])
    first = goal_xr + [0.012, 0.05, 0.0]  # the index fingertip at the first pinch (tests/webxr/page.mjs's hand)
    headset = Headset("openxr", T)
    np.testing.assert_allclose(headset.point(first), [0, 0, 0], atol=1e-3)
    np.testing.assert_allclose(headset.point(first + [0.3, 0.0, 0.0]), [0.3, 0, 0], atol=1e-3)  # the second on +x
