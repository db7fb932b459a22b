"""Hand action classification (hair.estimation.actions) on the workcell hand's own poses, and the stop
gesture stopping the arm."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hair.errors import InvalidInputError
from hair.estimation.actions import SHAPES, ActionClassifier, curls, orientation
from hair.runner import run_scenario
from hair.scenario import load_scenario
from hair.sim.layout import load_layout
from hair.sim.workcell import Workcell, posed_hand
from hair.types import ACTIONS, UNKNOWN


def _rot(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


@pytest.fixture(scope="module")
def poses():
    """Keypoints and HMD position of the workcell hand holding each named pose over the cube."""
    layout = load_layout("paper_arc")
    return {name: posed_hand(layout, name, over="cube") for name in ACTIONS}


def test_each_workcell_pose_is_classified_as_its_name(poses):
    clf = ActionClassifier()
    for name, (kp, head) in poses.items():
        probs = clf.probabilities(kp, head)
        assert clf.labels[int(np.argmax(probs))] == name, (name, probs.round(3))
        assert probs[ACTIONS.index(name)] > 0.9


def test_a_left_hand_is_classified_as_the_right_hand_it_mirrors(poses):
    """The workcell's right hand mirrored in a vertical plane through the HMD is a left hand in the same
    pose: the left-hand classifier names every pose (the stop gesture too: up, palm shown away), while
    the right-hand one, reading it as a right hand, curls its fingers the wrong way."""
    left, right = ActionClassifier(hand="left"), ActionClassifier()
    wrong = 0
    for name, (kp, head) in poses.items():
        m = kp.copy()
        m[:, 1] = 2 * head[1] - m[:, 1]  # head[1] is fixed by the plane through the HMD
        probs = left.probabilities(m, head)
        assert left.labels[int(np.argmax(probs))] == name and probs[ACTIONS.index(name)] > 0.9, (name, probs.round(3))
        np.testing.assert_allclose(probs, ActionClassifier().probabilities(kp, head), atol=1e-9)
        wrong += right.labels[int(np.argmax(right.probabilities(m, head)))] != name
    assert wrong == 4  # all but the open hand, whose straight fingers read the same either way
    with pytest.raises(InvalidInputError, match="hand must be 'right' or 'left', got 'both'"):
        ActionClassifier(hand="both")


def test_the_rigs_left_hand_shows_each_pose_to_the_left_hand_classifier():
    layout = load_layout("paper_arc")
    left = ActionClassifier(hand="left")
    for name in ACTIONS:
        kp, head = posed_hand(layout, name, over="cylinder", hand="left")
        probs = left.probabilities(kp, head)
        assert left.labels[int(np.argmax(probs))] == name and probs[ACTIONS.index(name)] > 0.9, (name, probs.round(3))


@pytest.mark.parametrize("noise_m, at_least", [(0.003, 0.95), (0.005, 0.95), (0.0075, 0.9)])
def test_classification_survives_keypoint_noise(poses, noise_m, at_least):
    """Signed curls keep noise from biasing straight fingers towards curled: the open hand and the stop
    gesture hold up at 7.5 mm too."""
    clf, rng = ActionClassifier(), np.random.default_rng(4)
    for name, (kp, head) in poses.items():
        labels = [clf.labels[int(np.argmax(clf.probabilities(kp + rng.normal(0, noise_m, kp.shape), head)))]
                  for _ in range(200)]
        assert np.mean([lab == name for lab in labels]) >= at_least, (name, noise_m)


def test_shape_features_do_not_depend_on_where_the_hand_is_or_how_it_turns(poses, rng):
    kp, _ = poses["point"]
    for _ in range(10):
        R = _rot(rng.normal(size=3), rng.uniform(0, np.pi))
        moved = (kp - kp[0]) @ R.T + rng.uniform(-1, 1, 3)
        np.testing.assert_allclose(curls(moved), curls(kp), atol=1e-9)
    assert curls(kp)[1] < 0.4 and np.all(curls(kp)[2:] > 2.0)  # the index straight, the others curled


def test_an_open_hand_is_a_stop_only_fingers_up_with_the_palm_shown_away(poses):
    """The stop pose turned so the palm faces the worker, or lying flat, is an open hand."""
    clf = ActionClassifier()
    kp, head = poses["stop"]
    palm = kp[[0, 5, 9, 13, 17]].mean(axis=0)
    assert orientation(kp, head)[0] > 0.9
    facing_worker = (kp - palm) @ _rot([0, 0, 1], np.pi).T + palm  # turned about the vertical
    flat = (kp - palm) @ _rot([0, 1, 0], np.pi / 2).T + palm  # fingers forward, palm down
    for turned in (facing_worker, flat):
        assert clf.labels[int(np.argmax(clf.probabilities(turned, head)))] == "open"
    # Without the HMD position the palm's facing is unknown: no stop.
    assert clf.labels[int(np.argmax(clf.probabilities(kp, None)))] == "open"


def test_the_label_changes_only_after_the_new_action_led_for_the_hold(poses):
    clf = ActionClassifier(hold_s=0.1)
    (grasp, head), (open_, _) = poses["grasp"], poses["open"]
    labels = [clf.update(k / 60, open_, head).label for k in range(10)]
    assert labels[0] == UNKNOWN and labels[-1] == "open"
    out = [clf.update(10 / 60 + k / 60, grasp, head).label for k in range(10)]
    first = out.index("grasp")
    assert 5 <= first <= 7  # 0.1 s at 60 Hz
    assert clf.update(1.0, open_, head).label == "grasp"  # one odd sample does not flip it
    lost = clf.update(1.02, None, head)
    assert lost.probs[-1] == 1.0 and not lost.seen


@pytest.mark.parametrize("bad, fragment", [
    (np.zeros((20, 3)), r"shape \(21, 3\), got \(20, 3\)"),
    (np.full((21, 3), np.nan), r"keypoints \[0, 1, 2"),
])
def test_bad_keypoints_are_refused_naming_what_is_wrong(bad, fragment):
    with pytest.raises(InvalidInputError, match=fragment):
        ActionClassifier().probabilities(bad)


def test_bad_sample_time_and_head_are_refused(poses):
    kp, head = poses["open"]
    with pytest.raises(InvalidInputError, match="the sample time t must be a finite number"):
        ActionClassifier().update(float("nan"), kp, head)
    with pytest.raises(InvalidInputError, match="head"):
        ActionClassifier().update(0.0, kp, [0.0, 1.0])


@pytest.mark.parametrize("kw, fragment", [(dict(sigma=0), "sigma must be a finite number > 0, got 0"),
                                          (dict(hold_s=-1), "hold_s must be a finite number >= 0, got -1"),
                                          (dict(up_min=2.0), "up_min must be a cosine in")])
def test_bad_classifier_parameters_are_refused(kw, fragment):
    with pytest.raises(InvalidInputError, match=fragment):
        ActionClassifier(**kw)


def test_prototypes_cover_every_shape_but_stop():
    assert set(SHAPES) == set(ACTIONS) - {"stop"}


@pytest.fixture(scope="module")
def stop_run():
    return run_scenario(load_scenario("stop_gesture"), seed=0, record=False)


@pytest.mark.slow
def test_the_stop_gesture_stops_the_arm_until_the_hand_is_lowered(stop_run):
    s = stop_run.summary
    robot = s["robot"]
    assert len(robot["gesture_stops"]) == 2
    assert all(x is not None and x < 1.0 for x in robot["gesture_stop_latency_s"])
    assert all(x is not None and x < 0.5 for x in s["action_latency_s"]["stop"])
    kinds = [e[1] for e in robot["events"]]
    assert kinds.count("stopped") == 2 and kinds.count("resumed") == 2
    # At rest from the stop until the resume, each time.
    ticks = stop_run.coworker.ticks
    t = np.array([tk.t for tk in ticks])
    q = np.array([tk.q for tk in ticks])
    q_ref = np.array([tk.q_ref for tk in ticks])
    events = robot["events"]
    for stop_t, latency in zip(robot["gesture_stops"], robot["gesture_stop_latency_s"]):
        resume_t = next(e[0] for e in events if e[1] == "resumed" and e[0] > stop_t)
        held = (t >= stop_t + latency) & (t < resume_t)
        assert held.sum() > 30
        assert np.abs(q_ref[held] - q_ref[held][0]).max() < 1e-3  # only the tail of the jerk-limited stop
        assert np.abs(q[held] - q[held][0]).max() < 5e-3  # the servos settle within 5 mrad
    assert s["action_accuracy"] > 0.95


@pytest.mark.slow
def test_no_stop_gesture_is_seen_in_the_paper_and_robot_scenarios():
    for name in ("paper_test1", "yield_random", "tracking_loss"):
        s = run_scenario(load_scenario(name), seed=0, record=False).summary
        assert "stop" not in {seg[2] for seg in s["actions"]}, name
        assert s["flinches"] == []
        # The first 0.1 s (the hold) and the samples just after a tracking loss are unknown.
        assert s["action_accuracy"] > (0.85 if name == "tracking_loss" else 0.95)
    assert run_scenario(load_scenario("yield_random"), seed=0, record=False).summary["robot"]["gesture_stops"] == []


def test_a_gesture_never_resumes_a_stop_it_did_not_make():
    """An operator's stop stays in force through a stop gesture and its release; the gesture is registered
    all the same (its own stop, owner gesture: issue 48), and its release resumes only itself."""
    from hair.coworker import Coworker
    from hair.robot.supervisor import RobotConfig
    from hair.types import Action, Estimate

    cell = Workcell(load_layout("paper_arc"), ghost=False)
    cw = Coworker(cell, RobotConfig(behaviour="yield", release_s=0.2), np.random.default_rng(0))
    idle = Estimate(0.0, np.array([0, 0, 0, 1.0, 0]), ("cylinder", "cube", "sphere"), "unknown", False, np.zeros(3))
    act = lambda t, label: Action(t, label, np.zeros(6), True)
    cw.supervisor.stop(0.0, "operator")
    for k in range(60):
        cw.decide(k / 60, idle._replace(t=k / 60), {"right": act(k / 60, "stop" if k < 20 else "open")})
    assert cw.supervisor.stopped and cw.gestures.stops == [0.0] and not cw.gestures.stopped
    assert cw.supervisor.stopped_by("operator") and not cw.supervisor.stopped_by("gesture")
    cw.supervisor.resume(1.0)
    for k in range(60, 120):
        cw.decide(k / 60, idle._replace(t=k / 60), {"right": act(k / 60, "stop" if k < 80 else "open")})
    assert cw.gestures.stops == [0.0, pytest.approx(1.0)] and not cw.supervisor.stopped  # stopped and released


def test_a_flinch_towards_the_worker_reads_as_stop_at_once_and_only_then(poses):
    kp, head = poses["open"]
    toward = (head - kp[0]) / np.linalg.norm(head - kp[0])

    def labels(speed, gap=False, **kw):
        clf = ActionClassifier(**kw)
        out = []
        for k in range(40):
            t = k / 60
            moved = kp + toward * speed * min(max(0, k - 20), 3) / 60  # still, 3 samples at ``speed``, still
            out.append(clf.update(t, None if (gap and k == 21) else moved, head))
        return out

    fast = labels(2.5)
    assert [a.label for a in fast][:20].count("stop") == 0
    first = next(k for k, a in enumerate(fast) if a.label == "stop")
    assert first == 21 and fast[first].flinch  # at once, no hold
    assert all(a.label == "stop" and a.flinch for a in fast[21:40])  # held (1 s by default) after it
    assert "stop" not in [a.label for a in labels(1.0)]  # a brisk reach is no flinch
    assert "stop" not in [a.label for a in labels(2.5, flinch_speed=float("inf"))]  # off
    short = labels(2.5, flinch_hold_s=0.1)
    assert short[-1].label == "open" and not short[-1].flinch  # the hold ran out (and the shape is open)
    with pytest.raises(InvalidInputError, match="flinch_speed must be a speed > 0"):
        ActionClassifier(flinch_speed=0)


def test_a_hand_reappearing_elsewhere_after_a_loss_is_no_flinch(poses):
    kp, head = poses["open"]
    clf = ActionClassifier()
    clf.update(0.0, kp, head)
    clf.update(1 / 60, None, head)
    jumped = kp + (head - kp[0]) * 0.5  # 40 cm towards the head, seen again two samples later
    assert not clf.update(2 / 60, jumped, head).flinch


@pytest.mark.slow
def test_the_flinch_scenario_stops_the_arm_and_lets_it_go_on():
    s = run_scenario(load_scenario("flinch"), seed=0, record=False).summary
    robot = s["robot"]
    assert len(s["flinches"]) == 1 and robot["gesture_stops"] == s["flinches"]
    stops = [e for e in robot["events"] if e[1] == "stopped"]
    assert [e[3] for e in stops] == ["the worker flinched"]
    assert robot["gesture_stop_latency_s"][0] < 1.0
    assert any(e[1] == "resumed" and e[0] > stops[0][0] for e in robot["events"])
    assert robot["conflicts"] == 0


def test_pointed_goal_is_the_goal_nearest_the_finger_ray():
    from hair.estimation.actions import pointed_goal

    goals = {"a": (1.0, 0.0, 0.0), "b": (0.0, 1.0, 0.0)}
    ray = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    assert pointed_goal(ray, goals) == "a"
    tilted = np.array([[0.0, 0.0, 0.0], [np.cos(0.35), 0.0, np.sin(0.35)]])  # 20 degrees off
    assert pointed_goal(tilted, goals) is None and pointed_goal(tilted, goals, max_angle_deg=25) == "a"
    assert pointed_goal(-ray, goals) is None  # behind the finger
    assert pointed_goal(None, goals) is None and pointed_goal(ray, {}) is None


def test_the_pointing_ray_comes_with_the_point_label_only(poses):
    clf = ActionClassifier()
    kp, head = poses["point"]
    actions = [clf.update(k / 60, kp, head) for k in range(10)]
    assert actions[-1].label == "point" and actions[-1].ray.shape == (2, 3)
    np.testing.assert_allclose(np.linalg.norm(actions[-1].ray[1]), 1.0)
    np.testing.assert_allclose(actions[-1].ray[0], head)  # from the eye (the HMD) ...
    along = actions[-1].ray[1] @ (kp[8] - head) / np.linalg.norm(kp[8] - head)
    assert along == pytest.approx(1.0)  # ... through the index fingertip
    assert all(a.ray is None for a in actions if a.label != "point")
    finger = ActionClassifier(ray="finger")
    last = [finger.update(k / 60, kp, head) for k in range(10)][-1]
    np.testing.assert_allclose(last.ray[0], kp[5])  # the finger's axis, when asked: from the index MCP
    no_head = [ActionClassifier().update(k / 60, kp, None) for k in range(10)][-1]
    if no_head.label == "point":
        np.testing.assert_allclose(no_head.ray[0], kp[5])  # without a head, the finger's axis


def test_the_eye_fingertip_ray_hits_where_the_finger_axis_misses_by_20_degrees():
    """A real-like point: the eye at the HMD, the fingertip lined up with the target from it, the finger
    itself pitched 20 degrees above that line (as real pointing's finger axis is, docs/robot.md)."""
    from hair.estimation.actions import pointed_goal, pointing_ray

    head = np.array([0.0, 0.0, 1.6])
    target = np.array([2.0, 0.5, 1.2])
    line = (target - head) / np.linalg.norm(target - head)
    tip = head + 0.6 * line
    up = np.cross(np.cross(line, [0.0, 0.0, 1.0]), line)
    up /= np.linalg.norm(up)
    axis = np.cos(np.radians(20)) * line + np.sin(np.radians(20)) * up  # the finger, 20 degrees above
    kp = np.full((21, 3), np.nan)  # only the index MCP and tip are tracked
    kp[8], kp[5] = tip, tip - 0.09 * axis
    goals = {"target": target, "above": target + np.array([0.0, 0.0, 1.0]), "beside": target + [0.0, 1.2, 0.0]}
    eye_ray = pointing_ray(kp, head)
    finger_ray = pointing_ray(kp, head, ray="finger")
    miss = np.degrees(np.arccos(finger_ray[1] @ (target - tip) / np.linalg.norm(target - tip)))
    assert miss == pytest.approx(20.0, abs=0.5)
    assert pointed_goal(eye_ray, goals) == "target" and pointed_goal(finger_ray, goals) != "target"
    offset = pointing_ray(kp, head, head_rot=np.eye(3), eye_offset=(0.0, 0.0, -0.05))
    np.testing.assert_allclose(offset[0], head - [0.0, 0.0, 0.05])  # the eye below the HMD's origin
    with pytest.raises(InvalidInputError, match="index MCP and tip"):
        pointing_ray(np.full((21, 3), np.nan), head)
    with pytest.raises(InvalidInputError, match="ray must be 'eye' or 'finger'"):
        pointing_ray(kp, head, ray="wrist")


def test_a_ray_between_two_goals_closer_than_the_gate_names_neither():
    from hair.estimation.actions import POINT_GATE_DEG, pointed_goal

    half = np.radians(0.4 * POINT_GATE_DEG)  # two goals 0.8 gates apart, seen from the origin
    goals = {"a": (np.cos(half), np.sin(half), 0.0), "b": (np.cos(half), -np.sin(half), 0.0)}
    assert pointed_goal(np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]), goals) is None
    at_a = np.array([[0.0, 0.0, 0.0], goals["a"]])
    assert pointed_goal(at_a, goals) is None  # right at one: the other is within the gate as well
    assert pointed_goal(at_a, {"a": goals["a"]}) == "a"
    # Beside a, away from b, by the pointing's scatter: b is outside the gate of the ray, but within the
    # gate of a, so the two still cannot be told apart.
    beside = np.radians(0.4 * POINT_GATE_DEG + 0.9 * POINT_GATE_DEG)
    ray = np.array([[0.0, 0.0, 0.0], [np.cos(beside), np.sin(beside), 0.0]])
    assert pointed_goal(ray, {"b": goals["b"]}) is None and pointed_goal(ray, {"a": goals["a"]}) == "a"
    assert pointed_goal(ray, goals) is None


@pytest.mark.slow
def test_in_assist_mode_the_arm_goes_where_the_worker_points():
    """The worker points at the sphere while looking at the cube: the estimate says cube, the pointing
    wins; then the worker looks and points at the cylinder."""
    result = run_scenario(load_scenario("point_goal"), seed=0, record=False)
    events = result.summary["robot"]["events"]
    sent = [e for e in events if e[1] == "chosen" and e[3].startswith("pointed at")]
    assert sent and sent[0][2] == "sphere"
    state_at = {round(e.t, 6): e.state for e in result.estimates}
    assert state_at[sent[0][0]] == "cube"  # the estimate disagreed, the pointing took precedence
    reached = [e[2] for e in events if e[1] == "reached"]
    assert reached[0] == "sphere" and reached[-1] == "cylinder"
    assert result.summary["robot"]["conflicts"] == 0


def test_a_pointed_goal_must_be_a_goal():
    from hair.coworker import Coworker
    from hair.robot.supervisor import RobotConfig
    from hair.types import Estimate

    cw = Coworker(Workcell(load_layout("paper_arc"), ghost=False), RobotConfig(behaviour="assist"), np.random.default_rng(0))
    idle = Estimate(0.0, np.array([0, 0, 0, 1.0, 0]), ("cylinder", "cube", "sphere"), "unknown", False, np.zeros(3))
    with pytest.raises(InvalidInputError, match="pointed goal 'table' is not one of"):
        cw.supervisor.tick(0.0, idle, pointed="table")


@pytest.mark.slow
@settings(max_examples=100, deadline=None)
@given(st.lists(st.one_of(st.none(), st.lists(st.floats(-2, 2, allow_nan=False), min_size=63, max_size=63)),
                min_size=1, max_size=20),
       st.one_of(st.none(), st.tuples(*[st.floats(-2, 2, allow_nan=False)] * 3)))
def test_any_hand_gives_finite_probabilities_and_a_known_label(hands, head):
    """Degenerate hands too (coincident joints, zero-length bones): probabilities stay finite, in
    [0, 1], sum to one, and the label is an action or unknown."""
    clf = ActionClassifier()
    for k, cells in enumerate(hands):
        kp = None if cells is None else np.reshape(cells, (21, 3))
        a = clf.update(k / 60, kp, None if head is None else np.array(head))
        assert np.all(np.isfinite(a.probs)) and np.all((a.probs >= 0) & (a.probs <= 1))
        assert a.probs.sum() == pytest.approx(1.0)
        assert a.label in clf.labels
    assert clf.update(1.0, np.zeros((21, 3)), np.zeros(3)).probs.sum() == pytest.approx(1.0)


def test_the_left_hands_stop_gesture_is_read_from_a_trace_file_and_a_live_stream(poses, tmp_path, capsys):
    import io

    from hair.cli import main
    from hair.estimation import GoalEstimator
    from hair.formats.trace import read_trace, write_goals, write_trace
    from hair.live.stream import stream_estimates
    from hair.types import Goal, Observation

    open_kp, head = poses["open"]
    stop_kp, _ = poses["stop"]
    left_stop = stop_kp.copy()
    left_stop[:, 1] = 2 * head[1] - left_stop[:, 1]  # the stop gesture, shown with the left hand
    gaze = np.array([1.0, 0.0, -0.5])
    obs = [Observation(k / 30, open_kp[0], head, gaze, open_kp, left_stop[0], None if k < 5 else left_stop)
           for k in range(30)]
    trace, goals = tmp_path / "trace.csv", tmp_path / "goals.json"
    write_trace(trace, obs)
    write_goals(goals, [Goal("cube", [0.5, 0.0, 0.85])])
    back = read_trace(trace)
    assert back[3].left_keypoints is None
    np.testing.assert_allclose(back[-1].left_keypoints, left_stop, atol=1e-5)
    out = tmp_path / "est.csv"
    assert main(["estimate", str(trace), "--goals", str(goals), "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "right hand actions:" in printed and "left hand actions:" in printed
    header, *rows = out.read_text().splitlines()
    names = header.split(",")
    last = dict(zip(names, rows[-1].split(",")))
    assert names[-2:] == ["action", "left_action"] and last["action"] == "open" and last["left_action"] == "stop"
    sink = io.StringIO()
    stream_estimates(trace.read_text().splitlines(True), GoalEstimator([Goal("cube", [0.5, 0.0, 0.85])]), sink)
    assert sink.getvalue().splitlines()[-1] == rows[-1]


def test_either_hands_stop_gesture_stops_the_arm_and_a_hand_out_of_view_keeps_it_stopped():
    from hair.coworker import Coworker
    from hair.estimation.actions import either_hand
    from hair.robot.supervisor import RobotConfig
    from hair.types import Action, Estimate

    act = lambda t, label, seen=True, flinch=False: Action(t, label, np.zeros(6), seen, flinch)
    assert either_hand(act(0, "open"), act(0, "stop")).label == "stop"
    assert either_hand(act(0, "stop"), act(0, "stop", flinch=True)).flinch
    assert either_hand(act(0, "grasp"), act(0, "point")).label == "point"
    assert either_hand(act(0, "unknown", seen=False), act(0, "grasp")).label == "grasp"
    assert either_hand(act(0, "open"), act(0, "grasp")).label == "open"
    assert not either_hand(act(0, "open"), act(0, "unknown", seen=False)).seen
    cell = Workcell(load_layout("paper_arc"), ghost=False)
    cw = Coworker(cell, RobotConfig(behaviour="yield", release_s=0.2), np.random.default_rng(0))
    idle = Estimate(0.0, np.array([0, 0, 0, 1.0, 0]), ("cylinder", "cube", "sphere"), "unknown", False, np.zeros(3))
    for k in range(60):  # the left hand shows the stop gesture, then drops out of view; the right stays open
        t = k / 60
        cw.decide(t, idle._replace(t=t), {"right": act(t, "open"),
                                          "left": act(t, "stop") if k < 20 else act(t, "unknown", seen=False)})
    assert cw.gestures.stops == [0.0] and cw.supervisor.stopped
    for k in range(60, 90):  # back in view, lowered: released after release_s
        t = k / 60
        cw.decide(t, idle._replace(t=t), {"right": act(t, "open"), "left": act(t, "open")})
    assert not cw.supervisor.stopped
