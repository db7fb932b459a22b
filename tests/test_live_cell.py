"""hair live --cell: the workcell as the twin of the real cell, stepped with the stream on a real WebSocket
connection: the worker posed from each frame, the arm under the supervisor and the safety layer."""

import json

import numpy as np
import pytest
from helpers import output_validator as _output_validator

from hair.live.cell import LiveCell, worker_state
from hair.live.send import frame_of
from hair.live.session import LiveSession
from hair.runner import run_scenario
from hair.scenario import load_scenario
from hair.types import Action, Observation


@pytest.fixture(scope="module")
def shared_goal():
    scenario = load_scenario("ssm_shared_goal")
    return scenario, run_scenario(scenario, seed=0, record=False)


@pytest.mark.slow
@pytest.mark.net
def test_the_twin_of_the_shared_bench_yields_and_stops_as_the_scripted_run_does(shared_goal):
    """The scripted run's HMD samples streamed over WebSocket to a live cell of the same layout and arm: the
    arm moves, yields the tray the worker heads for and stops protectively as the worker's hand comes near,
    within a sample of the scripted run's instants; every answer carries the arm's state and the layer's word."""
    pytest.importorskip("websockets")
    from helpers import websocket_server
    from websockets.sync.client import connect

    scenario, run = shared_goal
    frames = [json.dumps(frame_of(o)) for o in run.observations if o.t <= 4.0]

    def make():
        cell = LiveCell(scenario.layout, scenario.robot, rate_hz=scenario.sensors.rate_hz)
        return LiveSession(cell.goals, frame="cell", robot=cell)

    with websocket_server(make) as port, connect(f"ws://127.0.0.1:{port}") as ws:
        answers = []
        for frame in frames:
            ws.send(frame)
            answers.append(json.loads(ws.recv(timeout=30)))
    assert len(answers) == len(frames) and not any("error" in a for a in answers)
    validator = _output_validator()
    assert all(validator.is_valid(a) for a in answers), next(validator.iter_errors(answers[0]), None)
    broken = json.loads(json.dumps(answers[-1]))
    broken["robot"]["arm"]["q"] = broken["robot"]["arm"]["q"][:5]
    assert not validator.is_valid(broken)  # the schema states the twin's fields, not only that they exist
    events = [(round(t, 3), kind) for a in answers for t, kind, _ in a["robot"]["events"]]
    scripted = [(round(t, 3), kind) for t, kind, _, _ in run.summary["robot"]["events"] if t <= 4.0]
    live, want = [e for e in events if e[1] != "chosen"], [e for e in scripted if e[1] != "chosen"]
    assert [k for _, k in live] == [k for _, k in want]  # the twin plans from what the HMD measured: within a sample
    assert all(abs(a - b) <= 0.02 for (a, _), (b, _) in zip(live, want))
    assert ("yielded" in dict(map(reversed, events))) and ("stopped" in dict(map(reversed, events)))
    assert len({tuple(a["robot"]["arm"]["q"]) for a in answers}) > 50  # the arm moved
    assert any(a["robot"]["safety"]["action"] == "stop" for a in answers)
    assert all(a["robot"]["safety"]["mode"] == "scale" for a in answers)


def test_the_worker_is_posed_from_the_frame_and_a_lost_hand_stays_where_it_was():
    head, gaze = np.array([0.0, 0.0, 1.6]), np.array([0.0, 1.0, 0.0])
    joints = np.zeros((21, 3))
    joints[9], joints[5], joints[17] = (0.0, 0.1, 0.0), (-0.02, 0.08, 0.0), (0.03, 0.08, 0.0)
    joints += (0.2, 0.4, 1.0)
    obs = Observation(0.0, joints[0], head, gaze, joints)
    state = worker_state(obs, {"right": Action(0.0, "point", np.zeros(6), True)})
    assert state.body_yaw == pytest.approx(np.pi / 2) and np.allclose(state.head_pos, head)
    np.testing.assert_allclose(state.hand_rot[:, 0], (0.0, 1.0, 0.0), atol=1e-12)  # wrist to middle finger
    np.testing.assert_allclose(state.hand_rot[:, 1], (-1.0, 0.0, 0.0), atol=1e-12)  # little finger to index
    assert state.pose.flexion is not None and state.tracked and not state.left_tracked
    lost = worker_state(Observation(0.1, None, head, gaze), {}, state)
    assert not lost.tracked and np.allclose(lost.hand_pos, state.hand_pos) and np.allclose(lost.hand_rot, state.hand_rot)


@pytest.mark.slow
def test_a_long_session_keeps_a_bounded_history(shared_goal):
    scenario, run = shared_goal
    cell = LiveCell(scenario.layout, scenario.robot, rate_hz=scenario.sensors.rate_hz, keep_s=0.5)
    session = LiveSession(cell.goals, frame="cell", robot=cell)
    for o in run.observations[:200]:
        assert "error" not in session.handle(json.dumps(frame_of(o)))
    cw = cell.coworker
    assert 30 <= len(cw.ticks) <= 60 and len(cw.safety_ticks) == len(cw.ticks) == len(cw.judge.truth)
    assert cw.ticks[-1].t == pytest.approx(run.observations[199].t)


def test_the_cell_is_a_layout_or_a_scenario_with_an_arm_and_the_flags_override_it(capsys):
    import argparse

    from hair.cli import main
    from hair.cli.live import _cell

    def args(cell, **kw):
        return argparse.Namespace(cell=cell, robot=kw.get("robot"), arm_goals=kw.get("arm_goals"), safety=kw.get("safety"))

    layout, config = _cell(args("ssm_shared_goal"))
    want = load_scenario("ssm_shared_goal").robot
    assert layout == "shared_bench" and (config.behaviour, config.goals, config.safety.mode) == (
        want.behaviour, want.goals, want.safety.mode)
    layout, config = _cell(args("ssm_shared_goal", robot="assist", safety="hybrid", arm_goals="tray_left"))
    assert (config.behaviour, config.safety.mode, config.goals) == ("assist", "hybrid", ("tray_left",))
    layout, config = _cell(args("paper_arc"))
    assert layout == "paper_arc" and config.behaviour == "yield" and config.safety.mode == "scale"
    assert main(["live", "--cell", "paper_test1"]) == 2
    assert "--cell paper_test1: the scenario has no arm" in capsys.readouterr().err
    assert main(["live", "--cell", "paper_arc", "--arm-goals", "mug"]) == 2
    assert "robot goals ['mug'] are not in the layout" in capsys.readouterr().err


@pytest.mark.slow
def test_a_recorded_cell_session_is_a_workcell_recording_as_hair_run_makes(shared_goal, tmp_path):
    from hair.record.plot import read_series

    scenario, run = shared_goal
    cell = LiveCell(scenario.layout, scenario.robot, rate_hz=scenario.sensors.rate_hz)
    session = LiveSession(cell.goals, frame="cell", robot=cell, record=str(tmp_path / "s1"))
    answers = [session.handle(json.dumps(frame_of(o))) for o in run.observations[:120]]
    assert session.close() == str(tmp_path / "s1")
    rrd = tmp_path / "s1" / "recording.rrd"
    probs = read_series(rrd, "estimate/probability")
    assert len(probs["unknown"].values) == len(answers)
    np.testing.assert_allclose(probs["unknown"].values[-1], answers[-1]["probs"]["unknown"], atol=1e-6)
    safety = read_series(rrd, "safety")  # the layer's plots, as hair run records them
    assert safety and all(len(s.values) == len(answers) for s in safety.values())
    assert (tmp_path / "s1" / "trace.csv").is_file()


@pytest.mark.slow
@pytest.mark.net
def test_a_cell_session_streams_to_a_running_viewer_and_records_at_once(shared_goal, tmp_path):
    """--connect: the live cell's recording goes to a running Rerun server as the frames come (here the
    viewer-less `rerun --save`, which writes what it receives), and to the session's file beside it."""
    from helpers import rerun_server

    from hair.record.plot import read_series

    scenario, run = shared_goal
    live = tmp_path / "live.rrd"
    with rerun_server(live) as port:
        cell = LiveCell(scenario.layout, scenario.robot, rate_hz=scenario.sensors.rate_hz)
        session = LiveSession(cell.goals, frame="cell", robot=cell, record=str(tmp_path / "s1"), connect=port)
        answers = [session.handle(json.dumps(frame_of(o))) for o in run.observations[:90]]
        session.close()
    streamed = read_series(live, "estimate/probability")
    recorded = read_series(tmp_path / "s1" / "recording.rrd", "estimate/probability")
    assert len(streamed["unknown"].values) == len(answers)
    np.testing.assert_allclose(streamed["unknown"].values, recorded["unknown"].values, atol=1e-12)
    np.testing.assert_allclose(streamed["unknown"].values[-1], answers[-1]["probs"]["unknown"], atol=1e-6)


def test_the_viewer_flags_need_a_cell_and_a_live_address(capsys, tmp_path):
    from helpers import free_port

    from hair.cli import main

    assert main(["live", "--goals", "x.json", "--connect", "9876"]) == 2
    assert "--connect and --spawn stream the workcell of --cell" in capsys.readouterr().err
    assert main(["live", "--cell", "paper_arc", "--connect", str(free_port())]) == 2
    assert "no viewer or server listens" in capsys.readouterr().err
    from hair.cli.common import no_display

    if no_display():  # the tests run headless: a spawned viewer is refused before anything listens
        assert main(["live", "--cell", "paper_arc", "--spawn"]) == 2
        assert "--spawn's viewer" in capsys.readouterr().err
