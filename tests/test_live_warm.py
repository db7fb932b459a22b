"""Warming a live session just before its next frame is due (LiveSession.warm, hair.live.server.Pace):
the answers stay the same, and a server warms on a paced stream."""

import json
import time

import numpy as np
import pytest
from helpers import HEADSET_GOALS as GOALS
from helpers import headset_frames as _frames
from helpers import lsl_exchange, websocket_server

from hair.live.server import WARM_LEAD_S, Pace
from hair.live.session import LiveSession

pytestmark = pytest.mark.net


def test_a_steady_pace_says_when_the_next_frame_is_due_and_an_unsteady_one_says_nothing():
    pace = Pace(frames=8)
    for k in range(8):
        pace.arrived(k / 90)
        assert pace.warm_in(k / 90) is None  # not yet enough frames to go by
    pace.arrived(8 / 90)
    assert pace.warm_in(8 / 90) == pytest.approx(1 / 90 - WARM_LEAD_S)
    assert pace.warm_in(9 / 90) == 0.0  # already due: at once
    pace.arrived(8 / 90 + 0.1)  # one frame late by far
    assert pace.warm_in(8 / 90 + 0.1) is None
    fast = Pace(frames=8)
    for k in range(9):
        fast.arrived(k / 200)  # 200 Hz: no time to warm
    assert fast.warm_in(8 / 200) is None


def test_warming_leaves_every_answer_as_it_was():
    frames = _frames(np.array(GOALS[1].position))
    plain, warmed = LiveSession(GOALS), LiveSession(GOALS)
    for frame in frames:
        a = plain.handle(frame)
        b = warmed.handle(frame)
        warmed.warm()
        warmed.warm()  # a second warm with no new frame does nothing
        assert json.dumps(a) == json.dumps(b)
    assert warmed._shadow is not None and warmed._shadow._last_t == json.loads(frames[-1])["t"]
    assert plain._shadow is None


@pytest.mark.slow
def test_a_websocket_server_warms_a_paced_session_and_answers_as_without():
    pytest.importorskip("websockets")
    from websockets.sync.client import connect

    sessions: list[LiveSession] = []

    def make() -> LiveSession:
        sessions.append(LiveSession(GOALS))
        return sessions[-1]

    frames = _frames(np.array(GOALS[0].position))
    with websocket_server(make) as port, connect(f"ws://127.0.0.1:{port}") as ws:
        answers = []
        for frame in frames:
            ws.send(frame)
            answers.append(ws.recv(timeout=5))
            time.sleep(1 / 60)
    plain = LiveSession(GOALS)
    assert [json.loads(a) for a in answers] == [json.loads(json.dumps(plain.handle(f))) for f in frames]
    shadow = sessions[0]._shadow
    assert shadow is not None and shadow._last_t is not None and shadow._last_t > 0.5  # warmed through the stream


@pytest.mark.slow
def test_an_lsl_server_warms_a_paced_session():
    sessions: list[LiveSession] = []

    def make() -> LiveSession:
        sessions.append(LiveSession(GOALS))
        return sessions[-1]

    frames = _frames(np.array(GOALS[1].position))
    done, answers = lsl_exchange("hmd-warm", make, frames, pause_s=1 / 60)
    assert done == len(frames) and answers[-1]["state"] == "sphere"
    assert sessions[0]._shadow is not None and sessions[0]._shadow._last_t > 0.5  # LSL's clock: warmed on the way
