"""The supervisor's state machine on its own: estimates in, scheduled motions and events out; no MuJoCo."""

import itertools

import numpy as np
import pytest

from hair.errors import InvalidInputError
from hair.robot.planning import JointState
from hair.robot.schedule import ArmSchedule
from hair.robot.supervisor import RobotConfig, Supervisor
from hair.robot.ur5 import HOME_QPOS
from hair.types import Estimate

GOALS = ("a", "b", "c")
HOME = np.array(HOME_QPOS)
GOAL_Q = {g: HOME + np.array([0.4 * (k - 1), 0.2, -0.2, 0.0, 0.0, 0.0]) for k, g in enumerate(GOALS)}
DT = 1 / 60


def _estimate(t: float, state: str) -> Estimate:
    probs = np.full(len(GOALS) + 2, 0.0)
    labels = (*GOALS, "unknown", "irrational")
    probs[labels.index(state)] = 1.0
    return Estimate(t, probs, GOALS, state, True, np.full(len(GOALS), 0.5), 1.0)


def _supervisor(behaviour: str = "yield", seed: int = 0, **config) -> Supervisor:
    rest = JointState(HOME.copy(), np.zeros(6), np.zeros(6))
    return Supervisor(RobotConfig(behaviour=behaviour, **config), GOAL_Q, ArmSchedule(rest), np.random.default_rng(seed))


def _run(sup: Supervisor, states, t0: float = 0.0) -> float:
    t = t0
    for state in states:
        sup.tick(t, _estimate(t, state))
        t += DT
    return t


def _kinds(sup: Supervisor) -> list[tuple[str, str | None]]:
    return [(e.kind, e.goal) for e in sup.events]


def test_yield_chooses_a_goal_reaches_it_dwells_and_moves_on():
    sup = _supervisor()
    t = _run(sup, ["unknown"] * int(8 / DT))
    kinds = [k for k, _ in _kinds(sup)]
    assert kinds[0] == "chosen" and "reached" in kinds
    assert kinds.count("chosen") >= 2  # after the dwell, the next goal
    chosen = [g for k, g in _kinds(sup) if k == "chosen"]
    assert all(a != b for a, b in itertools.pairwise(chosen))  # never the same goal twice in a row
    assert sup.schedule.state(t).q.shape == (6,)


def test_yield_gives_up_a_goal_the_worker_heads_for():
    sup = _supervisor()
    _run(sup, ["unknown"])
    target = sup.goal
    t = _run(sup, [target] * 30, DT)
    assert ("yielded", target) in _kinds(sup)
    assert sup.goal != target or sup.mode in ("stopping", "retreating")
    _run(sup, [target] * int(6 / DT), t)
    assert all(g != target for k, g in _kinds(sup)[_kinds(sup).index(("yielded", target)) + 1:] if k == "chosen")


def test_ignore_never_yields_and_assist_goes_to_the_workers_goal():
    ignore = _supervisor("ignore")
    _run(ignore, ["unknown"])
    _run(ignore, [ignore.goal] * 60, DT)
    assert "yielded" not in [k for k, _ in _kinds(ignore)]
    assist = _supervisor("assist")
    t = _run(assist, ["unknown"] * 10)
    assert assist.goal is None and assist.mode == "idle"  # no goal of the worker: the arm waits
    t = _run(assist, ["b"] * int(4 / DT), t)
    assert ("chosen", "b") in _kinds(assist) and ("reached", "b") in _kinds(assist)
    _run(assist, ["c"] * 5, t)
    assert _kinds(assist)[-1] == ("chosen", "c")


def test_assist_holds_when_the_estimate_turns_unknown_mid_move():
    sup = _supervisor("assist")
    t = _run(sup, ["a"] * 40)  # past the preview: moving
    _run(sup, ["unknown"] * 3, t)
    assert ("held", "a") in _kinds(sup) and sup.mode == "holding"


def test_stop_halts_until_resume_and_then_carries_on_to_the_same_goal():
    sup = _supervisor()
    t = _run(sup, ["unknown"] * 45)
    goal = sup.goal
    sup.stop(t, "stop gesture")
    sup.stop(t, "again")  # a second stop changes nothing
    assert sup.stopped and _kinds(sup)[-1] == ("stopped", goal)
    t = _run(sup, ["unknown"] * 200, t + DT)
    assert np.allclose(sup.schedule.state(t).dq, 0.0, atol=1e-9)  # at rest, jerk-limited
    assert [k for k, _ in _kinds(sup)].count("chosen") == 1  # nothing new while stopped
    sup.resume(t)
    assert not sup.stopped and _kinds(sup)[-2:] == [("resumed", goal), ("chosen", goal)]


def test_the_lock_rule_needs_the_goal_held_for_lock_hold_s():
    sup = _supervisor(lock_threshold=0.8, lock_hold_s=0.2)
    assert sup.human_goal(0.0, _estimate(0.0, "a")) is None
    assert sup.human_goal(0.1, _estimate(0.1, "a")) is None
    assert sup.human_goal(0.2, _estimate(0.2, "a")) == "a"
    assert sup.human_goal(0.25, _estimate(0.25, "b")) is None  # a new candidate starts its own clock


def test_a_seed_gives_the_same_goal_order_and_bad_input_is_refused():
    a, b = _supervisor(seed=3), _supervisor(seed=3)
    _run(a, ["unknown"] * int(6 / DT))
    _run(b, ["unknown"] * int(6 / DT))
    assert _kinds(a) == _kinds(b)
    with pytest.raises(InvalidInputError, match="occupied goal"):
        a.tick(10.0, _estimate(10.0, "unknown"), occupied=["mug"])
    with pytest.raises(InvalidInputError, match="pointed goal 'mug'"):
        _supervisor("assist").tick(0.0, _estimate(0.0, "a"), pointed="mug")
    with pytest.raises(InvalidInputError, match="at least one goal pose"):
        Supervisor(RobotConfig(), {}, ArmSchedule(JointState(HOME, np.zeros(6), np.zeros(6))), np.random.default_rng(0))
    with pytest.raises(InvalidInputError, match="behaviour must be one of"):
        RobotConfig(behaviour="dance")


def test_assist_ignores_a_worker_goal_the_arm_does_not_work_at():
    labels = (*GOALS, "d")
    sup = Supervisor(RobotConfig(behaviour="assist"), GOAL_Q, ArmSchedule(JointState.at_rest(HOME)),
                     np.random.default_rng(0))
    t = 0.0
    for _ in range(30):  # the worker heads for "d", a goal beside the arm's three
        probs = np.zeros(len(labels) + 2)
        probs[3] = 1.0
        sup.tick(t, Estimate(t, probs, labels, "d", True, np.full(len(labels), 0.5), 1.0))
        t += DT
    assert sup.goal is None and sup.mode == "idle" and not sup.events


def test_a_policys_commands_move_hold_and_drive_the_arm_but_wait_while_stopped():
    sup = _supervisor()
    sup.command(0.0, "b")
    assert _kinds(sup) == [("chosen", "b")] and sup.mode == "moving"
    sup.command(DT, "b")  # already heading there: nothing new
    sup.command(2 * DT, None)  # hold: carry on
    assert len(sup.events) == 1
    end = sup.schedule.end_time()
    sup.command(end + DT, None)
    assert _kinds(sup)[-1] == ("reached", "b") and sup.mode == "dwelling"
    np.testing.assert_allclose(sup.schedule.state(end + DT).q, GOAL_Q["b"], atol=1e-9)
    t = end + 2 * DT
    sup.stop(t, "safety", by="safety")
    sup.command(t + DT, "c")  # stopped: the command waits
    assert sup.goal == "b" and _kinds(sup)[-1] == ("stopped", "b")
    sup.resume(t + 2 * DT, by="safety")
    v = np.array([0.3, 0.0, 0.0, 0.0, 0.0, 0.0])
    sup.command(t + 3 * DT, velocity=v, period=DT)
    assert sup.mode == "velocity" and sup.goal is None
    start, seg = sup.schedule.segment(t + 3 * DT)
    assert seg.duration >= DT  # jerk-limited: it takes at least the period, here longer
    np.testing.assert_allclose(sup.schedule.state(start + seg.duration).dq, v, atol=1e-9)
    with pytest.raises(InvalidInputError, match="exceeds the velocity limits"):
        sup.command(t + 4 * DT, velocity=v * 100, period=DT)
    with pytest.raises(Exception, match="not one of"):
        sup.command(t + 4 * DT, "z")


def test_a_protective_stop_during_a_gesture_stop_brakes_at_the_protective_limits():
    """A gesture's stop runs at the move limits; a protective stop that comes while it runs must not
    inherit it (the safety layer's S_s assumes its own, harder stop)."""
    from hair.robot.planning import JointLimits

    hard = JointLimits(acceleration=np.full(6, 20.0), jerk=np.full(6, 400.0))
    gesture, both = _supervisor(), _supervisor()
    t = _run(gesture, ["unknown"] * 45)
    _run(both, ["unknown"] * 45)
    assert np.abs(gesture.schedule.state(t).dq).max() > 0.3  # the arm is moving
    for sup in (gesture, both):
        sup.stop(t, "stop gesture", by="gesture")
    both.stop(t + 0.02, "protective stop", by="safety", limits=hard)
    start, seg = both.schedule.segment(t + 0.03)
    assert seg.kind == "stop" and seg.protective and start == pytest.approx(t + 0.02)
    soft_end = gesture.schedule.segment(t + 0.03)[0] + gesture.schedule.segment(t + 0.03)[1].duration
    assert start + seg.duration < soft_end - 0.1  # far shorter than the gesture's stop
    both.stop(t + 0.05, "again", by="operator")  # a softer stop after it changes nothing
    assert both.schedule.segment(t + 0.06)[1] is seg
