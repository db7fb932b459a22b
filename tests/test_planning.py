"""Ruckig trajectories stay within their limits, stop jerk-limited, and report Ruckig's errors."""

import numpy as np
import pytest

from hair.errors import InvalidInputError
from hair.robot.planning import (
    JointLimits,
    JointState,
    PlanningError,
    plan_move,
    plan_stop,
)
from hair.robot.schedule import ArmSchedule

LIMITS = JointLimits(velocity=[1.0, 1.0, 1.2, 1.5, 1.5, 2.0], acceleration=2.5, jerk=15.0)
DT = 1e-3


def _sample(traj):
    t = np.arange(0.0, traj.duration + DT, DT)
    states = [traj.at(x) for x in t]
    return np.array([s.q for s in states]), np.array([s.dq for s in states]), np.array([s.ddq for s in states])


def _within(q, dq, ddq, limits, slack=1e-6):
    jerk = np.diff(ddq, axis=0) / DT
    assert np.all(np.abs(dq) <= limits.velocity + slack)
    assert np.all(np.abs(ddq) <= limits.acceleration + slack)
    # Finite differences of a piecewise-constant jerk: at most the limit (plus rounding at switch points).
    assert np.all(np.abs(jerk) <= limits.jerk * (1 + 1e-3) + 1e-6)


@pytest.mark.parametrize("seed", range(5))
def test_moves_stay_within_velocity_acceleration_and_jerk_limits(seed):
    rng = np.random.default_rng(seed)
    start = JointState(rng.uniform(-2, 2, 6), rng.uniform(-0.5, 0.5, 6), rng.uniform(-1, 1, 6))
    traj = plan_move(start, rng.uniform(-2, 2, 6), LIMITS)
    q, dq, ddq = _sample(traj)
    _within(q, dq, ddq, LIMITS)
    np.testing.assert_allclose(q[0], start.q)
    np.testing.assert_allclose(dq[-1], 0.0, atol=1e-9)


def test_a_stop_from_full_speed_comes_to_rest_within_the_jerk_limit():
    move = plan_move(JointState.at_rest(np.zeros(6)), np.full(6, 3.0), LIMITS)
    cruise = move.at(0.5 * move.duration)
    assert np.abs(cruise.dq).max() == pytest.approx(LIMITS.velocity.min(), rel=1e-6)  # at full speed
    stop = plan_stop(cruise, LIMITS)
    q, dq, ddq = _sample(stop)
    _within(q, dq, ddq, LIMITS)
    np.testing.assert_allclose(stop.final.dq, 0.0, atol=1e-9)
    np.testing.assert_allclose(stop.final.ddq, 0.0, atol=1e-9)
    assert stop.duration < 1.0


def test_replanning_mid_motion_is_continuous():
    schedule = ArmSchedule(JointState.at_rest(np.zeros(6)))
    first = plan_move(JointState.at_rest(np.zeros(6)), np.ones(6), LIMITS)
    schedule.schedule(0.0, first)
    mid = schedule.state(0.6)
    schedule.schedule(0.6, plan_move(mid, -np.ones(6), LIMITS))
    before, after = schedule.state(0.6 - 1e-9), schedule.state(0.6 + 1e-9)
    np.testing.assert_allclose(before.q, after.q, atol=1e-6)
    np.testing.assert_allclose(before.dq, after.dq, atol=1e-5)
    np.testing.assert_allclose(schedule.final().q, -np.ones(6))


def test_a_non_finite_start_is_rejected_naming_the_field():
    bad = JointState(np.array([np.nan, 0, 0, 0, 0, 0]), np.zeros(6), np.zeros(6))
    with pytest.raises(InvalidInputError, match=r"start\.q must be 6 finite values"):
        plan_move(bad, np.zeros(6), LIMITS)


def test_ruckig_errors_become_planning_errors():
    from hair.robot.planning import _calculate, _input

    inp = _input(JointState.at_rest(np.zeros(6)), LIMITS)
    inp.target_position = [float("nan")] * 6  # past our checks: Ruckig itself refuses it
    with pytest.raises(PlanningError, match="Ruckig rejected the input of the move"):
        _calculate(inp, "move")


@pytest.mark.parametrize("kwargs", [dict(velocity=0.0), dict(acceleration=[1, 2]), dict(jerk=float("inf"))])
def test_bad_limits_are_rejected(kwargs):
    with pytest.raises(InvalidInputError, match="JointLimits"):
        JointLimits(**kwargs)


def test_a_bad_target_is_rejected():
    with pytest.raises(InvalidInputError, match="target_q"):
        plan_move(JointState.at_rest(np.zeros(6)), [0, 0, 0], LIMITS)
