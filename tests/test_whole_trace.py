"""GoalEstimator.run: the compiled kernel equals update sample by sample, and the state after it goes on."""

import dataclasses

import numpy as np
import pytest

from hair.bench.reaches import make_suite
from hair.errors import InvalidInputError
from hair.estimation import GoalEstimator, batch_kernel, whole_trace
from hair.types import Goal


@pytest.fixture(scope="module")
def traces():
    """One-hand reaches of the suite: 3 to 8 goals, 20 to 90 Hz, noise, pauses, with and without gaze."""
    return [(r.goals, list(r.observations)) for r in make_suite(60, 4) if r.observations[0].left_hand is None]


def _same(a, b) -> None:
    """Two lists of Estimates alike: probabilities, validation and φ to 1e-9, the same states and updates."""
    assert [e.state for e in a] == [e.state for e in b]
    assert [e.updated for e in a] == [e.updated for e in b]
    assert [e.t for e in a] == [e.t for e in b]
    np.testing.assert_allclose([e.probs for e in a], [e.probs for e in b], atol=1e-9, rtol=0)
    np.testing.assert_allclose([e.validation for e in a], [e.validation for e in b], atol=1e-9, rtol=0)
    np.testing.assert_allclose([e.phi for e in a], [e.phi for e in b], atol=1e-9, rtol=0)


@pytest.mark.parametrize("preset, params", [
    ("hair", {}), ("paper", {}), ("unity", {}),
    ("hair", {"decoder": "viterbi", "smooth": 3, "min_step": 0.01}),
    ("paper", {"min_step": 0.02, "decoder": "forward"}),
    ("hair", {"dwell_speed": 0.2}),
])
def test_a_compiled_run_equals_update_sample_by_sample(traces, preset, params):
    for goals, obs in traces[::3]:
        est = GoalEstimator(goals, preset, **params)
        ref = [est.update(o) for o in obs]
        _same(GoalEstimator(goals, preset, **params).run(obs, compiled=True), ref)


def test_the_state_after_a_compiled_run_goes_on_as_after_update(traces):
    (goals, first), (_, second) = traces[0], traces[1]
    later = [dataclasses.replace(o, t=o.t + first[-1].t + 1.0) for o in second]
    ref = GoalEstimator(goals)
    expect = [ref.update(o) for o in first + later]
    est = GoalEstimator(goals)
    got = est.run(first, compiled=True)
    assert est.estimate.probs == pytest.approx(expect[len(first) - 1].probs, abs=1e-9)
    _same(got + [est.update(o) for o in later], expect)
    assert est.path() == ref.path()


def test_a_goal_change_after_a_compiled_run_acts_on_the_rebuilt_state(traces):
    goals, obs = traces[2]
    extra = Goal("extra", (0.9, 0.9, 0.9))
    ref, est = GoalEstimator(goals), GoalEstimator(goals)
    for o in obs:
        ref.update(o)
    est.run(obs, compiled=True)
    ref.add_goal(extra)
    est.add_goal(extra)
    np.testing.assert_allclose(est.estimate.probs, ref.estimate.probs, atol=1e-9)
    assert est.estimate.goal_ids == ref.estimate.goal_ids


def test_long_traces_go_compiled_and_short_ones_do_not(traces, monkeypatch):
    calls = []
    kernel = batch_kernel.run_trace
    monkeypatch.setattr(batch_kernel, "run_trace", lambda *a: calls.append(len(a[0])) or kernel(*a))
    goals, obs = traces[0]
    monkeypatch.setattr(whole_trace, "COMPILED_MIN", len(obs))
    GoalEstimator(goals).run(obs)
    GoalEstimator(goals).run(obs[:-1])
    GoalEstimator(goals).run(obs, compiled=False)
    assert calls == [len(obs)]


def test_compiled_asks_for_a_fresh_estimator_with_goals(traces):
    goals, obs = traces[0]
    est = GoalEstimator(goals)
    est.update(obs[0])
    with pytest.raises(InvalidInputError, match="observed samples already"):
        est.run(obs[1:], compiled=True)
    with pytest.raises(InvalidInputError, match="no goals"):
        GoalEstimator(()).run(obs, compiled=True)
    est.reset()
    _same(est.run(obs, compiled=True), GoalEstimator(goals).run(obs, compiled=False))
