"""hair live guarding a real arm: the safety layer beside the arm's measured joint state, no simulator."""

from __future__ import annotations

import json

import numpy as np
import pytest
from helpers import GUARD_BASE as BASE
from helpers import GUARD_GOALS as GOALS
from helpers import guard_frame as _frame
from helpers import output_validator as _output_validator

from hair.errors import InvalidInputError
from hair.live.intent import RobotIntent
from hair.live.session import LiveSession
from hair.robot.kinematics import downward_rotation
from hair.robot.safety import SafetyConfig
from hair.robot.supervisor import RobotConfig
from hair.robot.ur5 import HOME_QPOS
from hair.types import Observation

HEAD = np.array([0.0, 0.0, 1.5])


def _session(mode: str = "stop") -> LiveSession:
    robot = RobotIntent(GOALS, RobotConfig(behaviour="yield", safety=SafetyConfig(mode=mode)), BASE, guard=True,
                        rate_hz=60.0)
    return LiveSession(GOALS, frame="cell", robot=robot)




def _tool_at(session: LiveSession, point: np.ndarray) -> np.ndarray:
    """Joint angles that put the arm's tool just above ``point``, tool down."""
    kin = session.robot.kinematics
    return kin.ik(point + [0.0, 0.0, 0.05], downward_rotation(point - BASE[:3, 3]), q0=np.array(HOME_QPOS)).q


def test_the_layer_measures_the_real_arm_where_it_is_not_where_it_was_planned():
    """The same frames before the plan sets off (the arm planned at home): with the measured arm at home
    and the hand at rest, the layer lets it be; with the measured arm beside the hand (the controller
    somewhere the plan never sent it), it stops the arm, and says so in every answer."""
    rest = np.array([0.15, -0.2, 0.95])
    home = (np.array(HOME_QPOS), np.zeros(6))
    calm = _session()
    answers = [calm.handle(_frame(k / 60, rest, home)) for k in range(20)]
    validator = _output_validator()
    assert all(validator.is_valid(a) for a in answers), next(validator.iter_errors(answers[0]), None)
    assert not any(a["robot"]["safety"]["stopped"] for a in answers)
    assert answers[-1]["robot"]["safety"]["arm_state"] == "measured" and answers[-1]["robot"]["safety"]["margin_m"] > 0

    near = _session()
    beside = (_tool_at(near, rest), np.zeros(6))
    answers = [near.handle(_frame(k / 60, rest, beside)) for k in range(20)]
    first = answers[0]["robot"]["safety"]
    assert first["action"] == "stop" and first["margin_m"] < 0 and first["separation_m"] < 0.1
    assert all(a["robot"]["stopped"] for a in answers)


def test_a_frame_without_the_arms_state_holds_a_protective_stop_until_one_comes():
    session = _session("scale")
    rest = np.array([0.15, -0.2, 0.95])
    home = (np.array(HOME_QPOS), np.zeros(6))
    with_state = [session.handle(_frame(k / 60, rest, home)) for k in range(5)]
    missing = [session.handle(_frame((5 + k) / 60, rest, None)) for k in range(5)]
    back = [session.handle(_frame((10 + k) / 60, rest, home)) for k in range(5)]
    assert not with_state[-1]["robot"]["stopped"]
    word = missing[0]["robot"]["safety"]
    assert word["arm_state"] == "missing" and word["stopped"] and "no measured arm state" in word["reason"]
    assert all(a["robot"]["stopped"] for a in missing)
    assert back[-1]["robot"]["safety"]["arm_state"] == "measured" and not back[-1]["robot"]["stopped"]


def test_a_controller_that_follows_the_plan_is_stopped_when_the_hand_comes_in():
    """A controller that executes the intent (its measured state the plan's): the arm sets off for a goal;
    the hand reaching across towards the arm slows it, then stops it, the separation falling."""
    session = _session("scale")
    rest, goal = np.array([-0.05, -0.3, 0.95]), np.array([0.5, 0.0, 0.95])
    answers = []
    for k in range(150):
        t = k / 60
        s = min(max((t - 1.2) / 0.8, 0.0), 1.0)  # the hand sets off at 1.2 s
        hand = rest + s * (goal - rest)
        ref = session.robot.schedule.state(t)
        answers.append(session.handle(_frame(t, hand, (ref.q, ref.dq))))
    moving = [a for a in answers[:70] if np.abs(np.array(a["robot"]["ghost"]["q"][0]) - HOME_QPOS).max() > 1e-3]
    assert moving, "the arm never set off"
    later = [a["robot"]["safety"]["action"] for a in answers if a["t"] > 1.2]
    assert "scale" in later and "stop" in later[later.index("scale"):]
    assert min(a["robot"]["safety"]["separation_m"] for a in answers) < answers[0]["robot"]["safety"]["separation_m"]


def test_the_plan_starts_where_the_real_arm_was_first_measured():
    """A cell's arm away from HOME when the session starts: the plan its controller follows starts there
    (no jump to HOME), and goes on smoothly from it as the arm sets off for a goal."""
    session = _session("scale")
    rest = np.array([-0.05, -0.3, 0.95])  # the hand well away from the arm
    away = np.array(HOME_QPOS) + [0.4, 0.2, -0.2, 0.1, 0.0, 0.0]
    answers = [session.handle(_frame(0.0, rest, (away, np.zeros(6))))]
    for k in range(1, 150):
        ref = session.robot.schedule.state(k / 60)  # a controller that follows the plan
        answers.append(session.handle(_frame(k / 60, rest, (ref.q, ref.dq))))
    first = np.array([a["robot"]["ghost"]["q"][0] for a in answers])
    np.testing.assert_allclose(first[0], away, atol=1e-4)  # answers round to 4 decimals
    assert np.abs(np.diff(first, axis=0)).max() < 0.05  # no jump anywhere: at most 3 rad/s at 60 Hz
    assert np.abs(first[-1] - away).max() > 0.05, "the arm never set off"
    assert not np.all(np.abs(first - np.array(HOME_QPOS)) < 1e-3, axis=1).any()  # never planned at HOME
    home = _session("scale")  # an arm at HOME: the plan as before, from HOME
    home.handle(_frame(0.0, rest, (np.array(HOME_QPOS), np.zeros(6))))
    np.testing.assert_allclose(home.robot.schedule.state(0.0).q, HOME_QPOS)


def test_bad_arm_states_are_named_and_an_unguarded_server_refuses_them():
    session = _session()
    rest = np.array([0.15, -0.2, 0.95])
    frame = json.loads(_frame(0.0, rest, (np.array(HOME_QPOS), np.zeros(6))))
    frame["arm"]["q"] = frame["arm"]["q"][:5]
    assert "arm/q" in session.handle(json.dumps(frame))["error"]
    frame["arm"]["q"] = list(HOME_QPOS)
    frame["arm"]["dq"] = [float("nan")] * 6
    assert "arm/dq" in session.handle(json.dumps(frame))["error"]
    del frame["arm"]["dq"]
    assert "dq" in session.handle(json.dumps(frame))["error"]
    plain = LiveSession(GOALS, frame="cell", robot=RobotIntent(GOALS, RobotConfig(behaviour="yield"), BASE))
    answer = plain.handle(_frame(0.0, rest, (np.array(HOME_QPOS), np.zeros(6))))
    assert "guards no real arm" in answer["error"]


def test_the_live_command_wants_an_arm_to_guard(capsys):
    from hair.cli import main

    assert main(["live", "--goals", "x.json", "--safety", "scale"]) == 2
    assert "--safety guards an arm" in capsys.readouterr().err


def test_measured_state_names_its_field():
    from hair.robot.guarding import measured_state

    with pytest.raises(InvalidInputError, match="arm/q"):
        measured_state([0.0] * 5, [0.0] * 6, 0.0, None)
    state = measured_state([0.0] * 6, [1.0] * 6, 0.1, (0.05, np.zeros(6)))
    np.testing.assert_allclose(state.ddq, 20.0)


@pytest.mark.net
def test_over_a_real_websocket_the_measured_arm_beside_the_hand_is_stopped():
    pytest.importorskip("websockets")
    from helpers import websocket_server
    from websockets.sync.client import connect

    rest = np.array([0.15, -0.2, 0.95])
    probe = _session()
    beside = (_tool_at(probe, rest), np.zeros(6))
    with websocket_server(lambda: _session()) as port, connect(f"ws://127.0.0.1:{port}") as ws:
        answers = []
        for k in range(10):
            ws.send(_frame(k / 60, rest, beside if k >= 5 else (np.array(HOME_QPOS), np.zeros(6))))
            answers.append(json.loads(ws.recv(timeout=10)))
    words = [a["robot"]["safety"] for a in answers]
    assert not any(w["stopped"] for w in words[:5]) and words[5]["action"] == "stop" and words[-1]["stopped"]


def test_the_twin_mirrors_the_real_arm_and_stops_while_its_state_is_missing():
    """--cell --arm measured: the simulated arm follows the joint state the frames carry (not the plan),
    the answer says it was measured, and frames without it hold a protective stop."""
    from hair.live.cell import LiveCell

    cell = LiveCell("shared_bench", RobotConfig(behaviour="yield", safety=SafetyConfig(mode="scale"),
                                                goals=("tray_left", "tray_right", "feeder_left", "feeder_right")),
                    rate_hz=60.0, real_arm=True)
    session = LiveSession(cell.goals, frame="cell", robot=cell)
    target = next(iter(cell.coworker.goal_q.values()))
    rest = np.array([0.25, -0.2, 0.95])
    answers = [session.handle(_frame(k / 60, rest, (target, np.zeros(6)))) for k in range(60)]
    assert not any("error" in a for a in answers)
    np.testing.assert_allclose(answers[-1]["robot"]["arm"]["q"], target, atol=0.05)  # the servos caught up
    assert answers[-1]["robot"]["safety"]["arm_state"] == "measured"
    missing = [session.handle(_frame((60 + k) / 60, rest, None)) for k in range(5)]
    assert all(a["robot"]["stopped"] and a["robot"]["safety"]["arm_state"] == "missing" for a in missing)
    np.testing.assert_allclose(missing[-1]["robot"]["arm"]["q"], target, atol=0.05)  # held where last seen
    validator = _output_validator()
    assert all(validator.is_valid(a) for a in answers + missing)


@pytest.fixture(scope="module")
def yield_run(tmp_path_factory):
    from hair.runner import run_scenario
    from hair.scenario import load_scenario

    out = tmp_path_factory.mktemp("yield_random")
    return out, run_scenario(load_scenario("yield_random"), seed=0, out=out, record=False)


@pytest.mark.slow
def test_a_run_writes_its_arms_measured_states_one_row_per_sample(yield_run):
    from hair.formats.arm_states import read_arm_states

    out, run = yield_run
    states = read_arm_states(out / "arm.csv")
    ticks = run.coworker.ticks
    assert len(states) == len(ticks) == len(run.observations)
    k = len(ticks) // 2
    assert states[k][0] == pytest.approx(ticks[k].t, abs=1e-6)
    np.testing.assert_allclose(states[k][1], ticks[k].q, atol=1e-6)
    np.testing.assert_allclose(states[k][2], ticks[k].dq, atol=1e-6)
    assert max(float(np.abs(dq).max()) for _t, _q, dq in states) > 0.5  # the arm moved
    from hair.cli.live import _calibration

    base = _calibration(str(out / "arm_base.json"), "--robot-base")  # as hair live --robot-base reads it
    np.testing.assert_allclose(base, run.coworker.T_world_base, atol=1e-9)


@pytest.mark.slow
@pytest.mark.net
def test_hair_live_send_arm_stands_in_for_a_robot_bridge(yield_run):
    """The run's trace and arm.csv sent over a real WebSocket to a server guarding a real arm: every
    answer says the arm's state was measured, and the layer's separation is the run's arm's."""
    pytest.importorskip("websockets")
    from helpers import websocket_server

    from hair.formats.arm_states import read_arm_states
    from hair.formats.trace import read_goals, read_trace
    from hair.live.send import arm_frames, send_websocket

    out, run = yield_run
    observations = read_trace(out / "trace.csv")[:120]
    arms = arm_frames(observations, read_arm_states(out / "arm.csv"))
    goals = read_goals(out / "goals.json")
    base = run.coworker.T_world_base

    def make():
        robot = RobotIntent(goals, RobotConfig(behaviour="yield", safety=SafetyConfig(mode="scale")), base,
                            guard=True, rate_hz=60.0)
        return LiveSession(goals, frame="cell", robot=robot)

    with websocket_server(make) as port:
        answers, _ = send_websocket(f"ws://127.0.0.1:{port}", observations, rate=600.0, arms=arms)
    assert len(answers) == 120 and not any("error" in a for a in answers)
    assert all(a["robot"]["safety"]["arm_state"] == "measured" for a in answers)
    assert all(a["robot"]["safety"]["separation_m"] > 0 for a in answers)


def test_bad_arm_states_files_and_a_run_without_one_are_refused(tmp_path, capsys):
    from hair.cli import main
    from hair.formats.arm_states import read_arm_states
    from hair.live.send import arm_frames

    (tmp_path / "arm.csv").write_text("t,q1\n0.0,0.1\n")
    with pytest.raises(InvalidInputError, match="missing"):
        read_arm_states(tmp_path / "arm.csv")
    header = "t," + ",".join(f"q{k}" for k in range(1, 7)) + "," + ",".join(f"dq{k}" for k in range(1, 7))
    (tmp_path / "arm.csv").write_text(header + "\n" + "1.0" + ",0" * 12 + "\n" + "0.5" + ",0" * 12 + "\n")
    with pytest.raises(InvalidInputError, match="row 3: t goes back"):
        read_arm_states(tmp_path / "arm.csv")
    (tmp_path / "arm.csv").write_text(header + "\n" + "0.0,x" + ",0" * 11 + "\n")
    with pytest.raises(InvalidInputError, match="row 2: q1 must be a number"):
        read_arm_states(tmp_path / "arm.csv")
    with pytest.raises(InvalidInputError, match="no arm state at t = 0.5"):
        arm_frames([Observation(0.5, [0.1, 0.0, 0.9])], [(0.0, np.zeros(6), np.zeros(6))])
    run = tmp_path / "run"
    run.mkdir()
    (run / "trace.csv").write_text("t,head_x,head_y,head_z,gaze_x,gaze_y,gaze_z,hand_x,hand_y,hand_z\n"
                                   "0.0,0,0,1.5,1,0,0,0.2,0,0.9\n")
    assert main(["live", "send", str(run), "--arm"]) == 2
    assert "has none" in capsys.readouterr().err


def test_a_measured_acceleration_stays_within_what_the_arm_can_do():
    from hair.robot.guarding import measured_state

    state = measured_state([0.0] * 6, [1.0] * 6, 0.011, (0.0, np.zeros(6)), max_acceleration=np.full(6, 4.0))
    np.testing.assert_allclose(state.ddq, 4.0)  # 91 rad/s^2 from two speeds 11 ms apart: noise, not the arm
