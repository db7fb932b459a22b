"""Eye gaze: a field of its own in the observation and the trace, the gaze with --gaze eyes, recorded by a
live session; and the eye model that measures what it buys (tools/bench_eyes.py)."""

import json

import numpy as np
import pytest
from helpers import HEADSET_GOALS as GOALS
from helpers import headset_frames as _frames

from hair.cli import main
from hair.errors import InvalidInputError
from hair.formats.trace import read_trace, write_trace
from hair.human.eyes import EYES
from hair.live.session import LiveSession
from hair.types import Observation


def test_the_eye_ray_is_its_own_field_and_becomes_the_gaze_on_request():
    obs = Observation(0.0, [0.2, 0.0, 0.9], [0.0, 0.0, 1.5], [1.0, 0.0, 0.0], eye_origin=[0.0, 0.03, 1.5],
                      eye_gaze=[0.0, 2.0, 0.0])
    assert np.allclose(obs.eye_gaze, [0.0, 1.0, 0.0]) and np.allclose(obs.gaze, [1.0, 0.0, 0.0])
    eyes = obs.with_eyes()
    assert np.allclose(eyes.gaze, [0.0, 1.0, 0.0]) and np.allclose(eyes.head, [0.0, 0.03, 1.5])
    blink = Observation(0.1, [0.2, 0.0, 0.9], [0.0, 0.0, 1.5], [1.0, 0.0, 0.0]).with_eyes()
    assert blink.head is None and blink.gaze is None  # no eye ray: no gaze
    with pytest.raises(InvalidInputError, match="eye_origin and Observation.eye_gaze must be given together"):
        Observation(0.0, eye_origin=[0.0, 0.0, 1.5])
    with pytest.raises(InvalidInputError, match="eye_gaze must be a non-zero direction"):
        Observation(0.0, eye_origin=[0.0, 0.0, 1.5], eye_gaze=[0.0, 0.0, 0.0])


def test_a_live_session_records_both_rays_and_hair_estimate_replays_either(tmp_path, capsys):
    goal = np.array(GOALS[1].position)
    session = LiveSession(GOALS, frame="openxr", gaze="eyes", record=tmp_path / "s")
    to_xr = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]])
    for k, text in enumerate(_frames(goal)):
        frame = json.loads(text)
        if k % 30 != 29:  # every 30th frame a blink
            frame["eye_gaze"] = {"origin": (to_xr @ [0.0, 0.0, 1.5]).tolist(),
                                 "direction": (to_xr @ (goal - [0.0, 0.0, 1.5])).tolist()}
        answer = session.handle(json.dumps(frame))
    assert answer["state"] == "sphere"
    folder = session.close()
    trace = read_trace(f"{folder}/trace.csv")
    assert sum(o.eye_origin is not None for o in trace) == 87 and all(o.head is not None for o in trace)
    assert np.allclose(trace[0].eye_gaze, (goal - [0.0, 0.0, 1.5]) / np.linalg.norm(goal - [0.0, 0.0, 1.5]), atol=1e-5)
    write_trace(tmp_path / "again.csv", trace)
    assert [o.eye_origin is None for o in read_trace(tmp_path / "again.csv")] == [o.eye_origin is None for o in trace]
    for gaze in ("head", "eyes"):
        assert main(["estimate", f"{folder}/trace.csv", "--goals", f"{folder}/goals.json", "--gaze", gaze,
                     "-o", str(tmp_path / f"{gaze}.csv")]) == 0
    plain = tmp_path / "plain.csv"
    write_trace(plain, [Observation(o.t, o.hand, o.head, o.gaze) for o in trace])
    assert main(["estimate", str(plain), "--goals", f"{folder}/goals.json", "--gaze", "eyes"]) == 2
    assert "has no eye-gaze columns" in capsys.readouterr().err


def test_the_eye_model_lands_on_the_target_about_the_hands_onset_and_blinks():
    rng = np.random.default_rng(3)
    t = np.arange(0.0, 60.0, 1 / 60)
    origin, start, target = np.array([0.0, 0.0, 1.5]), np.array([0.2, -0.2, 0.95]), np.array([0.5, 0.3, 0.85])
    gaze, seen = EYES.gaze(t, origin, start, target, 1.0, rng)
    to_target = (target - origin) / np.linalg.norm(target - origin)
    off = np.degrees(np.arccos(np.clip(gaze @ to_target, -1.0, 1.0)))
    assert off[t > 1.4].max() < 8.0 and off[t < 0.7].min() > 20.0  # at the start point first, then the target
    assert 0.005 < 1.0 - seen.mean() < 0.15  # 15 blinks a minute of 0.1-0.3 s


@pytest.mark.slow
@pytest.mark.net
def test_hair_live_send_replays_a_trace_as_a_headset_and_times_the_answers(tmp_path, capsys):
    """A run's trace sent to a live server over WebSocket, through the CLI: every frame answered, the
    estimate ending where the run's did; the session's processing times reported."""
    from helpers import websocket_server

    from hair.runner import run_scenario
    from hair.scenario import load_scenario
    from hair.sim.layout import load_layout

    run_scenario(load_scenario("paper_test1"), seed=0, out=tmp_path / "run", record=False)
    goals = load_layout("paper_arc").goals
    sessions = []

    def make() -> LiveSession:
        sessions.append(LiveSession(goals, frame="cell"))
        return sessions[-1]

    with websocket_server(make) as port:
        assert main(["live", "send", str(tmp_path / "run"), "--websocket", f"127.0.0.1:{port}", "--rate", "500"]) == 0
    out = capsys.readouterr().out
    assert "0 answered with an error; the last state sphere" in out and "ms p99" in out
    assert len(sessions[0].processing_s) == len(read_trace(tmp_path / "run" / "trace.csv"))
    assert "frames; received to answer sent" in sessions[0].processing()
    assert main(["live", "send", str(tmp_path / "run"), "--websocket", "127.0.0.1:9"]) == 2  # nothing listens
    assert "cannot connect" in capsys.readouterr().err


def test_serving_needs_its_goals(capsys):
    assert main(["live"]) == 2
    assert "hair live needs --goals FILE" in capsys.readouterr().err
