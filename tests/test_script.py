"""The scripted worker: minimum-jerk reaches, gaze lead, turns that carry the hand, ground truth."""

import itertools
import math

import numpy as np
import pytest

from hair.errors import InvalidInputError, UnknownNameError
from hair.sim.layout import load_layout
from hair.sim.script import REST_HAND, Script
from hair.sim.trajectory import Track, min_jerk


@pytest.fixture
def layout():
    return load_layout("paper_arc")


def _speeds(motion, t0, t1, n=200):
    ts = np.linspace(t0, t1, n)
    pos = np.array([motion.state(t).hand_pos for t in ts])
    return ts[1:], np.linalg.norm(np.diff(pos, axis=0), axis=1) / np.diff(ts)


def test_min_jerk_profile_starts_and_ends_at_rest():
    assert min_jerk(0.0) == 0.0 and min_jerk(1.0) == 1.0 and min_jerk(0.5) == pytest.approx(0.5)
    assert min_jerk(-1.0) == 0.0 and min_jerk(2.0) == 1.0


def test_a_reach_has_a_bell_shaped_speed_and_ends_on_the_grasp_point(layout):
    s = Script(layout)
    s.hold(0.5).reach("cube", duration=1.0)
    motion = s.build()
    ts, v = _speeds(motion, 0.5, 1.5)
    peak = ts[np.argmax(v)]
    assert peak == pytest.approx(1.0, abs=0.02)  # the speed peaks mid-reach
    assert v[0] < 0.05 * v.max() and v[-1] < 0.05 * v.max()  # and vanishes at both ends
    np.testing.assert_allclose(motion.state(1.5).hand_pos, layout.object("cube").grasp_point, atol=1e-12)


def test_a_curved_reach_passes_through_its_via_point(layout):
    via = np.array([0.3, -0.3, 1.1])
    s = Script(layout)
    s.reach("sphere", duration=1.0, via=via)
    motion = s.build()
    t_half = 0.5  # min_jerk(0.5) = 0.5: the Bezier midpoint
    np.testing.assert_allclose(motion.state(t_half).hand_pos, via, atol=1e-12)
    straight = Script(layout)
    straight.reach("sphere", duration=1.0)
    assert np.linalg.norm(straight.build().state(t_half).hand_pos - via) > 0.05


def test_the_gaze_turns_to_the_goal_before_the_hand_sets_off(layout):
    s = Script(layout, gaze_lead=0.3, gaze_shift=0.25)
    s.hold(1.0).reach("cylinder", duration=1.0)
    motion = s.build()
    at_start = motion.state(1.0)
    target = np.array(layout.object("cylinder").grasp_point) - at_start.head_pos
    assert at_start.head_rot[:, 0] @ target / np.linalg.norm(target) > 0.99  # already looking at it
    np.testing.assert_allclose(at_start.hand_pos, REST_HAND)  # while the hand has not moved yet
    before = motion.state(0.65)  # before the gaze shift (1.0 - 0.3 - ...)
    assert before.head_rot[:, 0] @ target / np.linalg.norm(target) < 0.95


def test_turning_the_body_carries_hand_and_gaze_and_heads_for_no_goal(layout):
    s = Script(layout)
    s.reach("cube", duration=1.0).turn_body(math.pi, duration=2.0)
    motion = s.build()
    before, after = motion.state(1.0), motion.state(3.0)
    np.testing.assert_allclose(after.hand_pos[:2], -before.hand_pos[:2], atol=1e-9)  # half a turn
    np.testing.assert_allclose(after.head_rot[:2, 0], -before.head_rot[:2, 0], atol=1e-9)
    assert motion.state(0.99).truth == "cube" and motion.state(2.0).truth is None


def test_ground_truth_segments_and_reaches(layout):
    s = Script(layout)
    s.hold(0.5).reach("cylinder", 1.0).hold(0.5).lift(0.05, 0.15).reach("cube", 1.0).retract(1.0)
    motion = s.build()
    assert [r.goal for r in motion.reaches] == ["cylinder", "cube"]
    rows = motion.truth_segments()
    assert [g for _, _, g in rows] == [None, "cylinder", None, "cube", None]
    assert rows[0][0] == 0.0 and rows[-1][1] == pytest.approx(motion.duration)


def test_tracking_loss_runs_alongside_the_next_actions(layout):
    s = Script(layout)
    s.hold(0.5).lose_tracking(0.4, at=0.8).reach("cube", 1.0)
    motion = s.build()
    assert motion.state(0.7).tracked and not motion.state(1.0).tracked and motion.state(1.25).tracked
    assert motion.duration == pytest.approx(1.5)


def test_hand_poses_blend_over_their_duration(layout):
    s = Script(layout)
    s.hand_pose("grasp", duration=1.0)
    motion = s.build()
    open_, mid, grasp = (motion.state(t).pose.flexion for t in (0.0, 0.5, 1.0))
    assert grasp[6] > mid[6] > open_[6]  # the middle finger's MCP curls


@pytest.mark.parametrize(
    "action, fragment",
    [
        (lambda s: s.hold(-1), "duration must be a finite duration > 0"),
        (lambda s: s.reach("cube", duration=float("nan")), "duration must be"),
        (lambda s: s.reach([0, 0]), "a target must be a goal name or a 3-D point"),
        (lambda s: s.lift(-0.1), "height must be"),
        (lambda s: s.turn_body(float("inf")), "angle must be finite"),
        (lambda s: s.reach("cube", hand="middle"), r"hand must be one of \['right', 'left'\], got 'middle'"),
        (lambda s: s.hand_pose("grasp", hand=None), "hand must be one of"),
    ],
)
def test_bad_script_actions_are_clear_errors(layout, action, fragment):
    with pytest.raises(InvalidInputError, match=fragment):
        action(Script(layout))


def test_unknown_goal_and_pose_list_what_exists(layout):
    with pytest.raises(UnknownNameError, match="goals: "):
        Script(layout).reach("pyramid")
    with pytest.raises(UnknownNameError, match=r"poses: \['grasp', 'open', 'point', 'pre_grasp', 'stop'\]"):
        Script(layout).hand_pose("wave")


def test_track_segments_may_not_overlap():
    track = Track(np.zeros(3))
    track.move(0.0, 1.0, np.ones(3))
    with pytest.raises(ValueError, match="overlaps"):
        track.move(0.5, 2.0, np.zeros(3))


def test_the_left_hand_has_its_own_timeline_and_only_a_script_that_uses_it_has_one(layout):
    right_only = Script(layout).reach("cube", 1.0).build()
    assert right_only.left is None and right_only.state(0.5).left_pos is None
    s = Script(layout)
    s.reach("cube", 1.0, hand="left").hand_pose("grasp", 0.3, hand="left")
    s.lose_tracking(0.2, at=0.4, hand="left")
    motion = s.build()
    state = motion.state(1.0)
    np.testing.assert_allclose(state.left_pos, layout.object("cube").grasp_point, atol=1e-12)
    np.testing.assert_allclose(state.hand_pos, REST_HAND)  # the right hand stayed at rest
    assert motion.pose_name_at(1.3, "left") == "grasp" and motion.pose_name_at(1.3) == "open"
    assert not motion.state(0.5).left_tracked and motion.state(0.5).tracked and state.left_tracked
    assert motion.reaches[0].hand == "left"


def test_the_measured_worker_rests_off_the_goal_and_points_the_head_off_it(layout):
    """The workcell's scripted worker moves as the same measured model as the reach suite
    (docs/human_model.json: rests a median 4.6 cm off the goal point, the head 36 degrees off it)."""
    from hair.human.model import MEASURED

    s = Script(layout, human="measured", rng=np.random.default_rng(3))
    names = [o.name for o in layout.objects]
    arrivals = []
    for k in range(90):
        name = names[k % len(names)]
        s.reach(name, duration=1.0)
        arrivals.append((s.now, name))
        s.hold(0.3)
    motion = s.build()
    offsets, angles = [], []
    for t, name in arrivals:
        state = motion.state(t)
        goal = np.asarray(layout.object(name).grasp_point)
        offsets.append(np.linalg.norm(state.hand_pos - goal))
        to = goal - state.head_pos
        angles.append(math.degrees(math.acos(np.clip(state.head_rot[:, 0] @ to / np.linalg.norm(to), -1, 1))))
    assert np.median(offsets) == pytest.approx(MEASURED.rest_offset_m[2], abs=0.01)
    assert np.median(angles) == pytest.approx(MEASURED.head_arrival_deg[2], abs=6.0)
    ideal = Script(layout).reach(names[0], duration=1.0).build()
    assert np.linalg.norm(ideal.state(1.0).hand_pos - np.asarray(layout.object(names[0]).grasp_point)) < 1e-6


def test_leaning_moves_the_torso_and_the_head_and_leaves_the_hands_on_their_path(layout):
    s = Script(layout).hold(0.5)
    s.reach("cube", duration=1.0)
    plain = Script(layout).hold(0.5)
    plain.reach("cube", duration=1.0)
    s.lean(forward=0.3, down=0.1, duration=0.5).hold(0.2)
    s.lean(left=-0.25, duration=0.5)
    plain.hold(1.2)
    leaning, upright = s.build(), plain.build()
    before, bent, aside = leaning.state(0.4), leaning.state(2.1), leaning.state(2.7)
    assert np.allclose(before.head_pos, upright.state(0.4).head_pos)
    assert np.allclose(bent.head_pos - upright.state(2.1).head_pos, [0.3, 0.0, -0.1], atol=1e-9)
    assert np.allclose(bent.body_pos - upright.state(2.1).body_pos, [0.3, 0.0, -0.1], atol=1e-9)
    assert np.allclose(aside.head_pos - upright.state(2.7).head_pos, [0.0, -0.25, 0.0], atol=1e-9)
    assert np.allclose(bent.hand_pos, upright.state(2.1).hand_pos)  # the hand stays on its goal
    with pytest.raises(InvalidInputError, match="at most 0.6 m"):
        Script(layout).lean(forward=0.8)
    with pytest.raises(InvalidInputError, match="finite"):
        Script(layout).lean(left=math.nan)


def test_a_reaim_keeps_the_nearer_of_two_aims_and_needs_a_point_first(layout):
    """A person keeps an aim the robot took and aims again one it did not; the script, blind to the
    robot, keeps the nearer aim to the target, so a re-aim never makes the point worse."""
    with pytest.raises(InvalidInputError, match="reaim: the right hand has not pointed"):
        Script(layout).reaim()
    improved = 0
    for seed in range(5):
        s = Script(layout, rng=np.random.default_rng(seed))
        s.point_at("sphere", duration=1.0, scatter_deg=10.0).hold(0.5)
        misses = [s._hand("right").pointed[3]]
        for _ in range(8):
            s.reaim(duration=0.3).hold(0.3)
            misses.append(s._hand("right").pointed[3])
        assert all(b <= a for a, b in itertools.pairwise(misses))
        improved += misses[-1] < misses[0]
    assert improved >= 3
    exact = Script(layout).point_at("sphere", scatter_deg=0.0)
    assert exact._hand("right").pointed[3] == pytest.approx(0.0, abs=1e-7)
