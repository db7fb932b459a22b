"""A live session survives any single bad frame: each is answered with an error naming the field, in one
line, and the session goes on as if it had not come (docs/live.md, "Limits")."""

import json

import numpy as np
import pytest
from helpers import HEADSET_GOALS, headset_frames

from hair.live import LiveSession
from hair.live.session import MAX_AHEAD_S, MAX_FRAME_BYTES


@pytest.fixture
def frames() -> list[str]:
    return headset_frames(np.array([0.5, 0.0, 0.85]))


def _good_after(session: LiveSession, frames: list[str]) -> list[dict]:
    return [session.handle(f) for f in frames]


def test_a_time_far_ahead_is_refused_and_the_clock_stays(frames):
    session = LiveSession(HEADSET_GOALS, frame="openxr")
    assert "error" not in session.handle(frames[0])
    far = json.loads(frames[1])
    far["t"] = 1e9
    answer = session.handle(json.dumps(far))
    assert answer["error"].startswith("t: ") and f"at most {MAX_AHEAD_S:g} s ahead" in answer["error"]
    assert all("error" not in a for a in _good_after(session, frames[1:]))  # the frames after it still count


def test_a_frame_nested_too_deep_is_answered_and_the_session_goes_on(frames):
    session = LiveSession(HEADSET_GOALS, frame="openxr")
    for deep in ("[" * 100_000 + "]" * 100_000, '{"t": 0.0, "head": ' + "[" * 5000 + "]" * 5000 + "}"):
        answer = session.handle(deep)
        assert "nested too deep" in answer["error"] and len(answer["error"]) < 120
    assert all("error" not in a for a in _good_after(session, frames))


def test_a_frame_over_the_size_limit_is_answered_in_one_line(frames):
    session = LiveSession(HEADSET_GOALS, frame="openxr")
    answer = session.handle(" " * (MAX_FRAME_BYTES + 1))
    assert answer["error"] == f"frame: {MAX_FRAME_BYTES + 1} bytes, more than the {MAX_FRAME_BYTES} a frame may have"
    assert "error" not in session.handle(frames[0])


@pytest.mark.parametrize("count", [20, 27, 40])
def test_a_wrong_joint_count_names_the_count_not_the_array(frames, count):
    session = LiveSession(HEADSET_GOALS, frame="openxr")
    frame = json.loads(frames[0])
    side = next(iter(frame["hands"]))
    frame["hands"][side]["joints"] = [[0.1, 0.2, 0.3]] * count
    answer = session.handle(json.dumps(frame))
    assert answer["error"].startswith(f"hands/{side}/joints") and str(count) in answer["error"]
    assert len(answer["error"]) < 200
