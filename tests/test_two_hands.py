"""TwoHandEstimator: a goal estimate per hand, reported for the hand that reaches."""

from __future__ import annotations

import io
import itertools
import subprocess
import sys

import numpy as np
import pytest
from helpers import arc_goals, reach

from hair.bench.quality import ESTIMATORS
from hair.errors import InvalidInputError, TraceFormatError, UnknownNameError
from hair.estimation import GoalEstimator, TwoHandEstimator
from hair.formats.trace import read_trace, write_goals, write_trace
from hair.live.stream import stream_estimates
from hair.types import Goal, Observation

RIGHT_REST = np.array([0.2, -0.3, 0.8])
LEFT_REST = np.array([0.2, 0.3, 0.8])


def _hands(moving, rest, which: str, gaze: bool = False, rest_noise: float = 0.0, seed: int = 0) -> list[Observation]:
    """Observations of one hand moving along ``moving`` (reach() samples) while the other rests at
    ``rest``; ``which`` names the moving hand. Without ``gaze``, head and gaze are missing."""
    rng = np.random.default_rng(seed)
    out = []
    for o in moving:
        still = rest + rng.normal(0.0, rest_noise, 3)
        right, left = (o.hand, still) if which == "right" else (still, o.hand)
        head, look = (o.head, o.gaze) if gaze else (None, None)
        out.append(Observation(o.t, right, head, look, left_hand=left))
    return out


def test_the_left_hands_reach_is_followed_while_the_right_rests():
    goals = arc_goals()
    obs = _hands(reach(LEFT_REST, goals[0].position, 1.2), RIGHT_REST, "left")
    both = TwoHandEstimator(goals).run(obs)
    assert both[-1].state == "cylinder" and both[-1].hand == "left"
    # One hand (the right, resting) sees no reach at all.
    assert GoalEstimator(goals).run(obs)[-1].state == "unknown"


def test_peers_of_the_benchmark_follow_the_same_active_hand():
    from hair.bench.quality import ESTIMATORS
    from hair.estimation.two_hands import HandSelector

    goals = arc_goals()
    obs = _hands(reach(LEFT_REST, goals[0].position, 1.2), RIGHT_REST, "left")
    active = HandSelector().run(obs)
    assert active[0] == 0 and active[-1] == 1  # the left hand takes over once it moves
    assert [e.hand for e in TwoHandEstimator(goals).run(obs)] == ["right" if a == 0 else "left" for a in active]
    peer = ESTIMATORS["nearest_goal"]
    post, names = peer.probabilities(goals, obs)
    # Nearest goal of the left hand, which ends on the cylinder; the resting right hand is nearest none.
    assert names[int(post[-1].argmax())] == "cylinder" and post[-1].max() > 0.9
    assert peer.timeline(goals, obs)[0.5][-1] == "cylinder"


def test_a_hand_resting_on_a_goal_does_not_mask_the_other_hands_reach():
    goals = arc_goals()
    est = TwoHandEstimator(goals)
    obs = _hands(reach(RIGHT_REST, goals[0].position, 1.2), goals[2].position, "right")
    out = est.run(obs)
    assert est.estimators[1].estimate.state == "sphere"  # the left hand, resting on the sphere, names it
    assert out[-1].state == "cylinder" and out[-1].hand == "right"
    assert {e.hand for e in out} == {"right"}


def test_the_active_hand_switches_to_the_one_that_sets_off():
    goals = arc_goals()
    first = _hands(reach(RIGHT_REST, goals[2].position, 1.0), LEFT_REST, "right")
    second = _hands(reach(LEFT_REST, goals[0].position, 1.0, t0=1.5), goals[2].position, "left")
    out = TwoHandEstimator(goals).run(first + second)
    at_one = max(k for k, e in enumerate(out) if e.t <= 1.0)
    assert out[at_one].state == "sphere" and out[at_one].hand == "right"
    assert out[-1].state == "cylinder" and out[-1].hand == "left"
    est = TwoHandEstimator(goals)
    est.run(first + second)
    assert est.active == "left" and est.estimate.state == "cylinder" and est.estimate.hand == "left"
    np.testing.assert_array_equal(est.estimate.probs, out[-1].probs)
    assert est.path() == est.estimators[1].path() and est.path()[-1] == "cylinder"
    switches = sum(a.hand != b.hand for a, b in itertools.pairwise(out))
    assert switches == 1


def test_resting_hands_do_not_trade_places_on_tracking_noise():
    goals = arc_goals()
    rng = np.random.default_rng(3)
    obs = [Observation(k / 60, RIGHT_REST + rng.normal(0, 0.01, 3), left_hand=LEFT_REST + rng.normal(0, 0.01, 3))
           for k in range(600)]
    assert {e.hand for e in TwoHandEstimator(goals).run(obs)} == {"right"}


def test_without_a_left_hand_it_is_the_one_hand_estimator():
    goals = arc_goals()
    obs = reach(RIGHT_REST, goals[1].position, 1.0)
    one, both = GoalEstimator(goals).run(obs), TwoHandEstimator(goals).run(obs)
    np.testing.assert_array_equal([e.probs for e in one], [e.probs for e in both])
    assert [e.state for e in one] == [e.state for e in both]
    assert {e.hand for e in both} == {"right"} and {e.hand for e in one} == {None}


def test_goals_change_for_both_hands_and_bad_settings_are_refused():
    est = TwoHandEstimator(arc_goals(), preset="paper", alpha=0.1)
    assert est.params.alpha == 0.1 and est.estimators[1].params.alpha == 0.1
    est.add_goal(Goal("box", [0.4, 0.0, 0.7]))
    est.remove_goal("cube")
    assert est.goal_ids == ("cylinder", "sphere", "box") == est.estimators[1].goal_ids
    with pytest.raises(UnknownNameError, match="no goal 'cube'"):
        est.remove_goal("cube")
    assert est.estimators[1].goal_ids == est.goal_ids  # a refused change leaves both hands alike
    with pytest.raises(InvalidInputError, match="window_s must be a finite number > 0, got 0"):
        TwoHandEstimator(arc_goals(), window_s=0)
    with pytest.raises(InvalidInputError, match="min_speed must be a finite number >= 0, got nan"):
        TwoHandEstimator(arc_goals(), min_speed=float("nan"))
    with pytest.raises(InvalidInputError, match="Observation.left_hand must be finite"):
        Observation(0.0, [0, 0, 0], left_hand=[0, np.inf, 0])
    with pytest.raises(InvalidInputError, match="update expects an Observation"):
        est.update((0.0, [0, 0, 0]))
    like = TwoHandEstimator.like(GoalEstimator(arc_goals(), preset="paper", beta=0.1))
    assert like.preset == "paper" and like.params.beta == 0.1


@pytest.mark.slow
def test_a_two_hand_trace_round_trips_and_is_estimated_with_both_hands(tmp_path):
    goals = arc_goals()
    obs = _hands(reach(LEFT_REST, goals[0].position, 1.2), RIGHT_REST, "left", gaze=True)
    obs[10] = Observation(obs[10].t, obs[10].hand, obs[10].head, obs[10].gaze)  # the left hand lost once
    trace, goals_file = tmp_path / "trace.csv", tmp_path / "goals.json"
    write_trace(trace, obs)
    write_goals(goals_file, goals)
    back = read_trace(trace)
    assert back[10].left_hand is None
    np.testing.assert_allclose(back[20].left_hand, obs[20].left_hand, atol=1e-6)
    out = tmp_path / "est.csv"
    proc = subprocess.run([sys.executable, "-m", "hair.cli", "estimate", str(trace), "--goals", str(goals_file),
                           "-o", str(out)], capture_output=True, text=True, timeout=60, check=False)
    assert proc.returncode == 0, proc.stderr
    assert "(both hands)" in proc.stdout
    header, *rows = out.read_text().splitlines()
    column = header.split(",").index("hand")
    assert rows[-1].split(",")[column] == "left" and rows[-1].split(",")[2] == "cylinder"
    # The live stream takes both hands from the header alike.
    sink = io.StringIO()
    stream_estimates(trace.read_text().splitlines(True), GoalEstimator(goals), sink)
    live = sink.getvalue().splitlines()
    assert live[0] == header and live[-1] == rows[-1]
    # A session with both hands is read by both hands in the quality bench too.
    assert ESTIMATORS["hair"].timeline(goals, back)[None][-1] == "cylinder"


def test_a_partial_left_hand_header_is_refused(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("t,head_x,head_y,head_z,gaze_x,gaze_y,gaze_z,hand_x,hand_y,hand_z,left_x,left_y\n")
    with pytest.raises(TraceFormatError, match=r"left-hand columns must be all of \['left_x', 'left_y', 'left_z'\]"):
        read_trace(path)


def test_the_running_fit_is_the_least_squares_slope_after_hours_of_samples():
    from hair.estimation.two_hands import MOVING_T, _Activity

    rng = np.random.default_rng(7)
    act = _Activity(0.25)
    t0, rate, v = 3.6e4, 90.0, np.array([0.3, -0.1, 0.05])  # ten hours into a session, a slow drift
    times = t0 + np.arange(5000) / rate
    points = 0.5 + np.outer(times - t0, v) + rng.normal(0.0, 0.01, (len(times), 3))
    for t, p in zip(times, points):
        speed, t_value = act.update(float(t), p)
    window = times >= times[-1] - 0.25
    slope = np.polyfit(times[window] - times[-1], points[window], 1)[0]
    assert speed == pytest.approx(np.linalg.norm(slope), rel=1e-6)
    assert t_value > MOVING_T  # 0.32 m/s under 1 cm of noise is plainly moving
    assert len(act._track) == window.sum()  # bounded by the window
    assert act.update(float(times[-1]) + 0.01, None) == (0.0, 0.0)  # a loss restarts the window


def test_both_hands_reaches_are_labelled_in_time_order():
    from hair.bench.labels import label_reaches

    goals = arc_goals()
    first = _hands(reach(RIGHT_REST, goals[2].position, 1.0), LEFT_REST, "right")
    rest = [Observation(1.0 + k / 60, goals[2].position, left_hand=LEFT_REST) for k in range(1, 30)]
    second = _hands(reach(LEFT_REST, goals[0].position, 1.0, t0=1.5), goals[2].position, "left")
    labels = label_reaches(first + rest + second, goals)
    assert [r.goal for r in labels] == ["sphere", "cylinder"]
    assert labels[0].t_end < 1.1 and labels[1].t_start > 1.4


# -- in the workcell ---------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def two_hands_run(tmp_path_factory):
    from hair.runner import run_scenario
    from hair.scenario import load_scenario

    out = tmp_path_factory.mktemp("two_hands")
    return run_scenario(load_scenario("two_hands"), seed=0, out=out, record=False), out


def test_the_workcell_worker_reaches_with_both_hands_and_the_estimate_follows_the_one_that_moves(two_hands_run):
    from hair.estimation.metrics import Segment, remove_blips

    result, out = two_hands_run
    states = [s.state for s in remove_blips([Segment(*row) for row in result.summary["states"]], 0.2)]
    assert states == ["unknown", "sphere", "cylinder", "cube"]
    assert result.summary["metrics"]["final_accuracy"] == 1.0 and result.summary["metrics"]["wrong_commits"] == 0.0
    hand_at = {e.t: e.hand for e in result.estimates}
    reaches = result.summary["reaches"]
    assert [r["hand"] for r in reaches] == ["right", "left", "left"]
    assert hand_at[min(hand_at, key=lambda t: abs(t - reaches[0]["t_end"]))] == "right"  # the sphere: right
    for scored in reaches[1:]:  # the cylinder and the cube: the left hand, while the right rests or returns
        assert hand_at[min(hand_at, key=lambda t: abs(t - scored["t_end"]))] == "left"
    assert result.summary["left_action_accuracy"] > 0.95
    # The run's trace carries both hands: replayed, it gives the run's estimate.
    trace = read_trace(out / "trace.csv")
    assert TwoHandEstimator.wanted(trace) and any(o.left_keypoints is not None for o in trace)
    replay = TwoHandEstimator(result.goals).run(trace)
    same = np.mean([a.state == b.state and a.hand == b.hand for a, b in zip(replay, result.estimates)])
    assert same > 0.99  # the trace rounds to 1 um


@pytest.mark.slow
def test_the_left_hands_stop_gesture_stops_the_arm_in_the_workcell():
    from hair.runner import run_scenario
    from hair.scenario import load_scenario

    result = run_scenario(load_scenario("left_stop"), seed=0, record=False)
    robot = result.summary["robot"]
    assert len(robot["gesture_stops"]) == 1 and robot["gesture_stop_latency_s"][0] < 0.6
    assert robot["conflicts"] == 0
    kinds = [e.kind for e in result.coworker.supervisor.events]
    assert "stopped" in kinds and "resumed" in kinds[kinds.index("stopped"):]
    assert "stop" in [a.label for a in result.actions["left"]] and "stop" not in [a.label for a in result.actions["right"]]


def test_a_goal_moves_for_both_hands():
    est = TwoHandEstimator(arc_goals())
    est.move_goal(Goal("cube", [0.45, 0.05, 0.8]))
    for hand in est.estimators:
        np.testing.assert_allclose(hand.goals[1].position, [0.45, 0.05, 0.8])


@pytest.mark.slow
def test_with_both_hands_the_yielding_arm_keeps_away_from_either_hand():
    import dataclasses

    from hair.runner import run_scenario
    from hair.scenario import load_scenario

    scenario = load_scenario("two_hands_yield")
    blind = dataclasses.replace(scenario, robot=dataclasses.replace(scenario.robot, avoid_hands=False))
    assert run_scenario(scenario, seed=0, record=False).summary["robot"]["conflicts"] == 0
    assert run_scenario(blind, seed=0, record=False).summary["robot"]["conflicts"] >= 1  # the held sphere


@pytest.mark.slow
def test_the_hmd_reader_reads_one_sample_as_a_trace_does():
    """HmdReader: the goal estimate and each hand's action, sample by sample or as a batch, alike."""
    from hair.estimation import GoalEstimator, HmdReader, TwoHandEstimator
    from hair.runner import run_scenario
    from hair.scenario import load_scenario

    result = run_scenario(load_scenario("two_hands"), record=False)
    observations = result.observations
    batch = HmdReader.for_trace(GoalEstimator(result.goals), observations)
    assert isinstance(batch.estimator, TwoHandEstimator) and set(batch.classifiers) == {"right", "left"}
    one = HmdReader(GoalEstimator(result.goals), two_hands=True, actions=("right", "left"))
    stepwise = [one.update(o) for o in observations]
    for a, b in zip(batch.run(observations), stepwise):
        np.testing.assert_allclose(a.estimate.probs, b.estimate.probs, atol=1e-9)
        assert a.estimate.state == b.estimate.state
        assert {h: x.label for h, x in a.actions.items()} == {h: x.label for h, x in b.actions.items()}
    assert [r.estimate.state for r in stepwise] == [e.state for e in result.estimates]
    with pytest.raises(InvalidInputError, match="hands must be among"):
        HmdReader(GoalEstimator(result.goals), actions=("middle",))
