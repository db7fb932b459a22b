import functools
import math
import re
import tracemalloc

import numpy as np
import pytest
from helpers import HEAD, arc_goals, reach
from hypothesis import given, settings
from hypothesis import strategies as st

from hair.errors import InvalidInputError, UnknownNameError
from hair.estimation import GoalEstimator as _GoalEstimator
from hair.estimation.emission import emission_one
from hair.estimation.metrics import estimate_segments, remove_blips
from hair.estimation.validation import circle_validation_one
from hair.types import Goal, Observation

# These tests check the paper's equations: the paper preset unless a test names another.
GoalEstimator = functools.partial(_GoalEstimator, preset="paper")

REST = np.array([0.15, -0.2, 0.95])


def _states(estimates, min_duration=0.0):
    return [s.state for s in remove_blips(estimate_segments(estimates), min_duration)]


def test_first_sample_only_sets_the_previous_hand_position(goals):
    est = GoalEstimator(goals)
    e = est.update(Observation(0.0, REST, HEAD, [1, 0, 0]))
    assert not e.updated
    assert e.state == "unknown"
    assert e.probs.tolist() == [0, 0, 0, 1, 0]


def test_first_update_from_the_initial_unknown_state(goals):
    est = GoalEstimator(goals)
    est.update(Observation(0.0, REST, HEAD, [1, 0, 0]))
    e = est.update(Observation(1 / 60, REST + [0.01, 0, 0], HEAD, [1, 0, 0]))
    assert e.updated
    # δ_1 = Π ⊙ B_1: only unknown carries mass, whatever the emission says about goals.
    assert e.probs.tolist() == [0, 0, 0, 1, 0]
    positions = [tuple(g.position) for g in goals]
    m = circle_validation_one(tuple(REST), tuple(REST + [0.01, 0, 0]), positions)
    np.testing.assert_allclose(e.validation[0], m[0] * max(0.0, float(np.dot([1, 0, 0], (goals[0].position - HEAD) / np.linalg.norm(goals[0].position - HEAD)))))
    # The second update already moves mass from unknown to the goals through beta.
    e2 = est.update(Observation(2 / 60, REST + [0.02, 0, 0], HEAD, [1, 0, 0]))
    b = emission_one(e2.validation.tolist(), e2.phi)
    raw = np.array([0.05 * b[0], 0.05 * b[1], 0.05 * b[2], 0.8 * b[3], 0.05 * b[4]])  # 1 - 3 beta - gamma
    np.testing.assert_allclose(e2.probs, raw / raw.sum())


@pytest.mark.parametrize("validation", ["circle", "sphere"])
@pytest.mark.parametrize("decoder", ["viterbi", "forward"])
def test_moving_straight_at_a_goal_while_looking_at_it_names_that_goal(goals, validation, decoder):
    est = GoalEstimator(goals, validation=validation, decoder=decoder)
    for goal in goals:
        est.reset()
        estimates = est.run(reach(REST, goal.position, 1.2))
        assert estimates[-1].state == goal.id
        assert estimates[-1].prob(goal.id) > 0.5


def test_facing_away_from_every_goal_drives_the_estimate_to_irrational(goals):
    est = GoalEstimator(goals)
    est.run(reach(REST, goals[1].position, 1.2))
    assert est.estimate.state == "cube"
    # Turn around: the hand moves behind the worker, the HMD faces -x; every goal is behind the gaze.
    back = np.array([-0.4, 0.1, 1.1])
    away = reach(goals[1].position, back, 1.5, t0=2.0, look=HEAD + [-1.0, 0.0, -0.3])
    estimates = est.run(away)
    assert estimates[-1].state == "irrational"
    assert estimates[-1].prob("irrational") > 0.9
    assert max(e.phi for e in estimates[-10:]) <= 0.5


def test_a_change_of_goal_passes_through_unknown(goals):
    est = GoalEstimator(goals)
    trace = reach(REST, goals[0].position, 1.2)
    trace += reach(goals[0].position, goals[1].position, 1.2, t0=trace[-1].t)
    states = _states(est.run(trace), 0.05)
    assert states == ["unknown", "cylinder", "unknown", "cube"]


def test_run_equals_repeated_update(goals, rng):
    trace = reach(REST, goals[0].position, 1.0) + reach(goals[0].position, goals[2].position, 1.0, t0=1.0)
    noisy = [
        Observation(o.t, None if 30 <= k < 40 else o.hand + rng.normal(0, 0.002, 3), None if k % 7 == 0 else o.head,
                    None if k % 7 == 0 else o.gaze)
        for k, o in enumerate(trace)
    ]
    for params in (dict(), dict(validation="sphere", min_step=0.003, decoder="forward", m=1)):
        a = GoalEstimator(goals, **params).run(noisy)
        online = GoalEstimator(goals, **params)
        b = [online.update(o) for o in noisy]
        assert [e.state for e in a] == [e.state for e in b]
        assert [e.updated for e in a] == [e.updated for e in b]
        np.testing.assert_allclose([e.probs for e in a], [e.probs for e in b], atol=1e-12)


def test_run_continues_where_update_left_off(goals):
    trace = reach(REST, goals[2].position, 1.2)
    whole = GoalEstimator(goals).run(trace)
    split = GoalEstimator(goals)
    first = [split.update(o) for o in trace[:20]]
    rest = split.run(trace[20:])
    np.testing.assert_allclose([e.probs for e in first + rest], [e.probs for e in whole], atol=1e-12)


def test_tracking_loss_keeps_the_estimate_standing(goals):
    est = GoalEstimator(goals)
    est.run(reach(REST, goals[1].position, 1.0))
    before = est.estimate
    lost = [est.update(Observation(2.0 + k / 60, None, HEAD, [1, 0, 0])) for k in range(30)]
    assert all(not e.updated for e in lost)
    assert all(e.state == before.state and np.array_equal(e.probs, before.probs) for e in lost)
    assert lost[-1].t == pytest.approx(2.0 + 29 / 60)


def test_a_hand_that_does_not_move_brings_no_update(goals):
    est = GoalEstimator(goals, min_step=0.01)
    est.update(Observation(0.0, REST))
    assert not est.update(Observation(0.1, REST + [0.005, 0, 0])).updated
    assert est.update(Observation(0.2, REST + [0.02, 0, 0])).updated


def test_zero_goals_leave_only_unknown_and_irrational():
    est = GoalEstimator([])
    estimates = est.run(reach(REST, [0.5, 0, 0.9], 1.0))
    assert estimates[-1].probs.shape == (2,)
    assert {e.state for e in estimates} <= {"unknown", "irrational"}
    assert estimates[-1].state == "irrational"  # φ = 0 with no goals: nothing to move towards


def test_goals_added_and_removed_mid_run(goals):
    est = GoalEstimator(goals[:2])
    est.run(reach(REST, goals[1].position, 1.0))
    assert est.estimate.state == "cube"
    est.add_goal(goals[2])
    assert est.goal_ids == ("cylinder", "cube", "sphere")
    assert est.estimate.probs[2] == 0.0
    assert est.estimate.probs.sum() == pytest.approx(1.0)
    est.remove_goal("cube")
    assert est.goal_ids == ("cylinder", "sphere")
    assert est.estimate.state == "unknown"  # the mass only cube held moved to unknown
    estimates = est.run(reach(goals[1].position, goals[2].position, 1.2, t0=2.0))
    assert estimates[-1].state == "sphere"
    assert estimates[-1].probs.shape == (4,)


def test_a_moved_goal_keeps_its_mass_and_is_reached_where_it_now_is(goals):
    est = GoalEstimator(goals)
    est.run(reach(REST, goals[1].position, 1.0))
    before = est.estimate.probs.copy()
    moved = Goal("cube", goals[1].position + [0.0, -0.3, 0.0])  # the cube moved towards the sphere
    est.move_goal(moved)
    assert est.goal_ids == ("cylinder", "cube", "sphere") and est.estimate.state == "cube"
    np.testing.assert_array_equal(est.estimate.probs, before)
    second = reach(goals[1].position, moved.position, 1.0, t0=2.0, look=moved.position)
    assert est.run(second)[-1].state == "cube"
    unmoved = GoalEstimator(goals)  # the same hand and gaze, the cube where it was: the sphere
    unmoved.run(reach(REST, goals[1].position, 1.0))
    assert unmoved.run(second)[-1].state == "sphere"
    with pytest.raises(UnknownNameError, match="no goal 'box' to move"):
        est.move_goal(Goal("box", [0, 0, 0]))
    with pytest.raises(InvalidInputError, match="move_goal expects a Goal"):
        est.move_goal(("cube", [0, 0, 0]))


def test_path_follows_the_map_state_and_is_bounded(goals):
    est = GoalEstimator(goals, lag=32)
    est.run(reach(REST, goals[0].position, 1.5))
    path = est.path()
    assert len(path) == 32
    assert path[-1] == est.estimate.state == "cylinder"


@pytest.mark.slow
def test_memory_stays_bounded_over_25000_updates(goals, rng):
    est = GoalEstimator(goals, lag=64)
    hands = np.cumsum(rng.normal(0, 0.01, (25_000, 3)), axis=0)
    obs = [Observation(k / 60, h, HEAD, [1, 0, 0]) for k, h in enumerate(hands)]
    for o in obs[:5_000]:
        est.update(o)
    tracemalloc.start()
    base, _ = tracemalloc.get_traced_memory()
    for o in obs[5_000:]:
        est.update(o)
    grown = tracemalloc.get_traced_memory()[0] - base
    tracemalloc.stop()
    assert len(est._window) == est.params.m - 1
    assert len(est._viterbi._ring) == 64
    assert grown < 200_000  # bytes: a few estimates' worth, not 20,000 updates' worth (some 100 bytes each)


# -- bad input ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("preset", ["paper", "hair"])
def test_duplicate_goal_ids_are_rejected_naming_them(preset):
    with pytest.raises(InvalidInputError, match=r"duplicates \['a'\]"):
        GoalEstimator([Goal("a", [0, 0, 0]), Goal("a", [1, 0, 0])], preset=preset)
    est = GoalEstimator([Goal("a", [0, 0, 0])], preset=preset)
    with pytest.raises(InvalidInputError, match="'a' already exists"):
        est.add_goal(Goal("a", [1, 1, 1]))


@pytest.mark.parametrize("preset", ["paper", "hair"])
def test_removing_an_unknown_goal_lists_the_goals(goals, preset):
    with pytest.raises(ValueError, match=r"no goal 'box' to remove; goals: \['cylinder', 'cube', 'sphere'\]"):
        GoalEstimator(goals, preset=preset).remove_goal("box")


def test_too_many_goals_for_beta_and_gamma_say_how_many_are_allowed():
    many = arc_goals(20)
    with pytest.raises(InvalidInputError, match="at most 19 goals"):
        GoalEstimator(many)
    est = GoalEstimator(many[:19])
    with pytest.raises(InvalidInputError, match="at most 19 goals"):
        est.add_goal(many[19])
    GoalEstimator(many, beta=0.04)  # 20 * 0.04 + 0.05 <= 1


@pytest.mark.parametrize(
    "params, fragment",
    [
        (dict(m=0), "m must be an integer >= 1, got 0"),
        (dict(m=2.5), "m must be an integer"),
        (dict(validation="square"), "validation must be 'circle' or 'sphere', got 'square'"),
        (dict(decoder="smoother"), "decoder must be"),
        (dict(min_step=-0.1), "min_step must be a finite length >= 0"),
        (dict(phi_threshold=1.5), "phi_threshold must lie in"),
        (dict(alpha=1.2), "alpha must be a probability"),
        (dict(lag=0), "lag must be an integer"),
    ],
)
def test_invalid_parameters_are_rejected_naming_field_and_value(goals, params, fragment):
    with pytest.raises(InvalidInputError, match=fragment.replace("(", r"\(").replace("[", r"\[")):
        GoalEstimator(goals, **params)


def test_unknown_parameter_and_preset_list_what_exists(goals):
    with pytest.raises(UnknownNameError, match=r"unknown estimator parameter\(s\) \['alhpa'\]; parameters: \['alpha'"):
        GoalEstimator(goals, alhpa=0.2)
    with pytest.raises(UnknownNameError, match=r"unknown preset 'fast'; presets: \['hair', 'paper', 'unity'\]"):
        GoalEstimator(goals, preset="fast")


@pytest.mark.parametrize("preset", ["paper", "hair"])
def test_update_rejects_anything_but_an_observation(goals, preset):
    with pytest.raises(InvalidInputError, match="expects an Observation"):
        GoalEstimator(goals, preset=preset).update((0.0, [0, 0, 0]))


@pytest.mark.parametrize("preset", ["paper", "hair"])
def test_run_equals_repeated_update_for_each_preset(goals, rng, preset):
    trace = reach(REST, goals[0].position, 1.0) + reach(goals[0].position, goals[2].position, 1.0, t0=1.0)
    noisy = [Observation(o.t, o.hand + rng.normal(0, 0.004, 3), o.head, o.gaze) for o in trace]
    a = GoalEstimator(goals, preset=preset).run(noisy)
    online = GoalEstimator(goals, preset=preset)
    b = [online.update(o) for o in noisy]
    assert [e.state for e in a] == [e.state for e in b]
    np.testing.assert_allclose([e.probs for e in a], [e.probs for e in b], atol=1e-12)


def test_per_goal_beta_allows_any_number_of_goals():
    many = arc_goals(300, spread_deg=80)
    est = GoalEstimator(many, beta=0.5, beta_per_goal=True)
    est.run(reach(REST, many[150].position, 1.0))
    assert est.estimate.probs.shape == (302,)


def test_gaze_updates_need_the_likelihood_emission(goals):
    with pytest.raises(InvalidInputError, match="gaze_updates needs emission='likelihood'"):
        GoalEstimator(goals, gaze_updates=True)


def test_commit_threshold_reports_unknown_until_a_goal_is_probable_enough(goals):
    trace = reach(REST, goals[1].position, 1.2)
    kw = dict(decoder="forward", emission="likelihood", kappa=5.0, kappa_gaze=50.0)
    strict = GoalEstimator(goals, commit=0.75, **kw).run(trace)
    loose = GoalEstimator(goals, commit=0.3, **kw).run(trace)
    first = lambda es: next(k for k, e in enumerate(es) if e.state == "cube")
    assert first(loose) < first(strict)
    for e in strict:
        assert e.state != "cube" or e.prob("cube") >= 0.75


# -- properties --------------------------------------------------------------------------------------

_coord = st.floats(-2.0, 2.0, allow_nan=False)
_point = st.tuples(_coord, _coord, _coord)


@st.composite
def _observations(draw):
    n = draw(st.integers(0, 40))
    out = []
    for k in range(n):
        hand = draw(st.one_of(st.none(), _point))
        head = draw(st.one_of(st.none(), _point))
        gaze = draw(_point.filter(lambda p: sum(x * x for x in p) > 1e-6)) if head is not None else None
        out.append(Observation(k / 60, hand, head, gaze))
    return out


@pytest.mark.slow
@settings(max_examples=150, deadline=None)
@given(
    goal_points=st.lists(_point, max_size=6),
    observations=_observations(),
    validation=st.sampled_from(["circle", "sphere"]),
    decoder=st.sampled_from(["viterbi", "forward"]),
    min_step=st.sampled_from([0.0, 0.05]),
    preset=st.sampled_from(["paper", "hair"]),
)
def test_probabilities_stay_finite_in_unit_interval_and_sum_to_one(goal_points, observations, validation, decoder,
                                                                     min_step, preset):
    goals = [Goal(f"g{i}", p) for i, p in enumerate(goal_points)]
    est = GoalEstimator(goals, preset=preset, validation=validation, decoder=decoder, min_step=min_step)
    for e in est.run(observations) + [est.update(o) for o in observations]:
        assert np.all(np.isfinite(e.probs))
        assert np.all((e.probs >= 0.0) & (e.probs <= 1.0))
        assert e.probs.sum() == pytest.approx(1.0, abs=1e-9)
        assert e.state in est.labels


def test_commit_no_gaze_is_stricter_only_without_gaze(goals):
    trace = reach(REST, goals[1].position, 1.2)
    blind = [Observation(o.t, o.hand) for o in trace]
    first = lambda es: next((k for k, e in enumerate(es) if e.state == "cube"), len(es))
    assert first(_GoalEstimator(goals, commit_no_gaze=0.999).run(blind)) > first(_GoalEstimator(goals).run(blind))
    # With gaze the ordinary threshold applies.
    assert first(_GoalEstimator(goals, commit_no_gaze=0.999).run(trace)) == first(_GoalEstimator(goals).run(trace))
    with pytest.raises(InvalidInputError, match="commit_no_gaze must be None or a probability"):
        _GoalEstimator(goals, commit_no_gaze=1.5)


def _gaze_at(goals, target, times, turn=0.0):
    """A still hand and a gaze from HEAD at ``target``, turned by ``turn`` rad/s about the vertical."""
    ahead = target - HEAD
    out = []
    for t in times:
        c, s = math.cos(turn * t), math.sin(turn * t)
        g = np.array([c * ahead[0] - s * ahead[1], s * ahead[0] + c * ahead[1], ahead[2]])
        out.append(Observation(float(t), REST, HEAD, g / np.linalg.norm(g)))
    return out


def test_commit_fixation_names_the_goal_a_resting_gaze_is_on_sooner(goals):
    trace = _gaze_at(goals, goals[1].position, np.arange(1, 60) / 60)
    first = lambda es: next((k for k, e in enumerate(es) if e.state == "cube"), len(es))
    plain = _GoalEstimator(goals, commit_heading=None, commit_fixation=None).run(trace)
    fixed = _GoalEstimator(goals, commit_heading=None, commit_fixation=0.6).run(trace)
    assert first(fixed) < first(plain) < len(trace)
    # It is a reading of the same belief: the probabilities do not change.
    np.testing.assert_array_equal([e.probs for e in fixed], [e.probs for e in plain])
    # The gaze must be at rest: a gaze still turning faster than fixation_speed commits as before.
    assert [e.state for e in _GoalEstimator(goals, commit_heading=None, commit_fixation=0.6, fixation_speed=1e-9).run(
        _gaze_at(goals, goals[1].position, np.arange(1, 60) / 60, turn=1e-3))] == [e.state for e in plain]


def test_a_sweeping_gaze_is_not_a_fixation(goals):
    # The gaze sweeps across all three goals at 1.5 rad/s: the gate never opens.
    trace = _gaze_at(goals, goals[0].position, np.arange(1, 60) / 60, turn=-1.5)
    plain = [e.state for e in _GoalEstimator(goals, commit_heading=None, commit_fixation=None).run(trace)]
    assert [e.state for e in _GoalEstimator(goals, commit_heading=None, commit_fixation=0.3).run(trace)] == plain
    # (a gate that let any speed through would name goals the sweep passes)
    assert [e.state for e in _GoalEstimator(goals, commit_heading=None, commit_fixation=0.3, fixation_speed=100.0).run(trace)] != plain


def test_a_sweeping_gaze_does_not_hold_the_goals_it_heads_past(goals):
    # The gaze sweeps across the goals (60 degrees apart) at 1.5 rad/s. Read 0.5 s ahead, it leaves each
    # goal it passes no later than the plain threshold does (and heads for the next sooner)...
    trace = _gaze_at(goals, goals[0].position, np.arange(1, 60) / 60, turn=-1.5)
    # The heading gate alone: without gaze_off_goals, which reads a gaze between the goals as none.
    est = functools.partial(_GoalEstimator, gaze_off_goals=0.0)
    last = lambda states, goal: max(k for k, s in enumerate(states) if s == goal)
    plain = [e.state for e in est(goals, commit_fixation=None, commit_heading=None).run(trace)]
    ahead = [e.state for e in est(goals, commit_fixation=None, commit_heading=0.3, fixation_lead=0.5).run(trace)]
    now = [e.state for e in est(goals, commit_fixation=None, commit_heading=0.3, fixation_lead=0.0).run(trace)]
    for goal in ("cylinder", "cube"):
        assert last(ahead, goal) <= last(plain, goal)
        # ...while read where it points now (no lead), the lower threshold holds a goal it is leaving.
        assert last(now, goal) > last(plain, goal)


def test_the_gate_names_only_the_goal_the_gaze_heads_for(goals):
    # The gaze rests on the cube: a belief whose top goal is another never passes the lower threshold.
    est = _GoalEstimator(goals, commit_fixation=None, commit_heading=0.01)
    for o in _gaze_at(goals, goals[1].position, np.arange(1, 20) / 60):
        est.update(o)
    assert est._heading_goal() == 1
    probs = np.zeros(len(goals) + 2)
    probs[0], probs[-2] = 0.5, 0.5
    assert est._state_index(probs, 0) == len(goals)  # unknown, not goals[0]
    probs[0], probs[1] = 0.0, 0.5
    assert est._state_index(probs, 1) == 1


@pytest.mark.parametrize("field, value, message", [
    ("commit_fixation", 1.5, "commit_fixation must be None or a probability in (0, 1], got 1.5"),
    ("commit_heading", 0.0, "commit_heading must be None or a probability in (0, 1], got 0.0"),
    ("fixation_window", 0.0, "fixation_window must be a finite number > 0 [s], got 0.0"),
    ("fixation_speed", float("nan"), "fixation_speed must be a finite number > 0 [rad/s], got nan"),
    ("fixation_lead", float("nan"), "fixation_lead must be a finite number >= 0 [s], got nan"),
    ("fixation_lead", -0.1, "fixation_lead must be a finite number >= 0 [s], got -0.1"),
])
def test_bad_fixation_parameters_are_named(goals, field, value, message):
    with pytest.raises(InvalidInputError, match=re.escape(message)):
        _GoalEstimator(goals, **{field: value})
    # Without a commitment threshold (the MAP state) it has nothing to lower, and changes nothing.
    trace = _gaze_at(goals, goals[1].position, np.arange(1, 30) / 60)
    assert ([e.state for e in _GoalEstimator(goals, commit=None).run(trace)]
            == [e.state for e in _GoalEstimator(goals, commit=None, commit_fixation=None, commit_heading=None).run(trace)])


# -- the authors' Unity code, as explicit options ---------------------------------------------------


def test_transposed_transition_swaps_the_off_diagonal_terms():
    from hair.estimation.hmm import Transition

    tr = Transition(0.3, 0.05, 0.05, 0.1, transposed=True)
    np.testing.assert_allclose(tr.matrix(3), Transition(0.3, 0.05, 0.05, 0.1).matrix(3).T)


def test_transposed_viterbi_step_equals_dense_max_product(rng):
    from hair.estimation.hmm import Transition, ViterbiDecoder

    tr = Transition(0.3, 0.05, 0.05, 0.1, transposed=True)
    t = tr.matrix(3)
    dec = ViterbiDecoder(tr, 3)
    delta = np.r_[0, 0, 0, 1.0, 0]
    for k, b in enumerate(rng.dirichlet(np.ones(5), size=20)):
        delta = delta * b if k == 0 else (delta[:, None] * t).max(axis=0) * b
        delta /= delta.max()
        dec.step(np.log(b).tolist())
        np.testing.assert_allclose(np.exp(dec.log_delta), delta, atol=1e-12)


def test_phi_mode_mean_averages_the_window_means_over_goals(goals):
    est = GoalEstimator(goals, phi_mode="mean", m=1)
    est.update(Observation(0.0, REST, HEAD, [1, 0, 0]))
    e = est.update(Observation(1 / 60, REST + [0.01, 0, 0], HEAD, [1, 0, 0]))
    assert e.phi == pytest.approx(e.validation.mean())
    paper = GoalEstimator(goals, m=1)
    paper.update(Observation(0.0, REST, HEAD, [1, 0, 0]))
    assert paper.update(Observation(1 / 60, REST + [0.01, 0, 0], HEAD, [1, 0, 0])).phi == pytest.approx(e.validation.max())


def test_smoothing_reports_the_mode_of_the_last_states(goals, rng):
    trace = reach(REST, goals[0].position, 1.0) + reach(goals[0].position, goals[2].position, 1.0, t0=1.0)
    noisy = [Observation(o.t, o.hand + rng.normal(0, 0.002, 3), o.head, o.gaze) for o in trace]
    raw = [e.state for e in GoalEstimator(goals).run(noisy)]
    smoothed = [e.state for e in GoalEstimator(goals, smooth=5).run(noisy)]
    from collections import Counter

    for k in range(len(raw)):
        window = raw[max(0, k - 4): k + 1]
        top = max(Counter(window).values())
        assert Counter(window)[smoothed[k]] == top
    online = GoalEstimator(goals, smooth=5)
    assert [online.update(o).state for o in noisy] == smoothed


def test_the_unity_preset_runs_the_paper_parameters_the_unity_way(goals):
    est = _GoalEstimator(goals, preset="unity")
    assert est.params.alpha == 0.3 and est.params.transpose_T and est.params.smooth == 5
    assert est.params.phi_mode == "mean" and est.params.phi_threshold == 0.2
    estimates = est.run(reach(REST, goals[1].position, 1.2))
    assert np.isfinite([e.probs for e in estimates]).all()


# -- the hair preset's dwell evidence and hand low-pass ----------------------------------------------

LIKELIHOOD = dict(decoder="forward", emission="likelihood", kappa=5.0, kappa_gaze=50.0, commit=0.8, min_step=0.05,
                  dwell=0.0, hand_tau=0.0, gaze_updates=False, kappa_near=0.0, commit_no_gaze=None, gaze_dt=0.0)


def _rest_at(point, t0: float, duration: float, rate: float = 60.0) -> list[Observation]:
    return [Observation(t0 + k / rate, np.asarray(point, float)) for k in range(1, int(duration * rate) + 1)]


def test_dwell_names_the_goal_a_still_hand_rests_at(goals):
    """Without gaze, a hand resting on the cube says nothing in the paper (no motion, no update); with
    dwell evidence it names the cube, and sooner for a larger dwell."""
    trace = _rest_at(goals[1].position, 0.0, 1.0)
    assert not any(e.updated for e in _GoalEstimator(goals, **LIKELIHOOD).run(trace))
    first = lambda es: next((k for k, e in enumerate(es) if e.state == "cube"), None)
    slow = _GoalEstimator(goals, **{**LIKELIHOOD, "dwell": 5.0}).run(trace)
    fast = _GoalEstimator(goals, **{**LIKELIHOOD, "dwell": 40.0}).run(trace)
    assert all(e.updated for e in fast[1:])
    assert fast[-1].state == "cube" and first(fast) is not None
    assert first(slow) is None or first(slow) > first(fast)


def test_dwell_needs_a_goal_within_near_m(goals):
    """A hand resting 20 cm from every goal brings no dwell update."""
    trace = _rest_at(np.array(goals[1].position) - [0.2, 0.0, 0.0], 0.0, 0.5)
    est = _GoalEstimator(goals, **{**LIKELIHOOD, "dwell": 40.0, "near_m": 0.05})
    assert not any(e.updated for e in est.run(trace))


def test_dwell_evidence_after_a_tracking_gap_is_capped(goals):
    """The first sample after a long tracking loss brings at most 0.1 s of dwell evidence."""
    target = goals[1].position
    gap = [Observation(0.0, target), Observation(0.05, target), Observation(0.15, target)]
    long_gap = [Observation(0.0, target), Observation(0.05, target), Observation(5.0, target)]
    a = _GoalEstimator(goals, **{**LIKELIHOOD, "dwell": 10.0}).run(gap)
    b = _GoalEstimator(goals, **{**LIKELIHOOD, "dwell": 10.0}).run(long_gap)
    np.testing.assert_allclose(a[-1].probs, b[-1].probs, atol=1e-12)
    assert a[-1].probs[1] > a[1].probs[1]


def test_hand_low_pass_averages_tracking_noise(goals, rng):
    """On a noisy reach the low-passed hand moves more consistently towards the true goal: the
    validation of the true goal is higher on average, and wrong updates rarer."""
    trace = reach(REST, goals[1].position, 1.5, rate=90)
    noisy = [Observation(o.t, o.hand + rng.normal(0, 0.02, 3)) for o in trace]
    means = {}
    for tau in (0.0, 0.05):
        es = [e for e in _GoalEstimator(goals, **{**LIKELIHOOD, "hand_tau": tau}).run(noisy) if e.updated]
        means[tau] = np.mean([e.validation[1] for e in es])
    assert means[0.05] > means[0.0] + 0.05


def test_hand_low_pass_restarts_after_a_tracking_loss(goals):
    """A hand that reappears elsewhere is taken where it is, not dragged from where it was lost."""
    a, b = np.array(goals[0].position) + [-0.3, 0, 0.1], np.array(goals[2].position) + [-0.1, 0, 0.05]
    trace = [Observation(0.0, a), Observation(0.1, None), Observation(0.2, b)]
    kw = dict(LIKELIHOOD, min_step=0.0)
    plain = _GoalEstimator(goals, **kw).run(trace)
    smooth = _GoalEstimator(goals, **{**kw, "hand_tau": 0.2}).run(trace)
    np.testing.assert_allclose(smooth[-1].validation, plain[-1].validation, atol=1e-12)


def _looking(goal, rate: float, duration: float, t0: float = 0.0) -> list[Observation]:
    """A still hand at REST, the head at HEAD looking at ``goal``, sampled at ``rate``; the first sample
    has no HMD pose (so that no sample lacks a predecessor's time step)."""
    head = np.array(HEAD, float)
    gaze = np.asarray(goal.position, float) - head
    out = [Observation(t0, np.asarray(REST, float))]
    out += [Observation(t0 + k / rate, np.asarray(REST, float), head, gaze) for k in range(1, int(duration * rate) + 1)]
    return out


def test_gaze_dt_makes_the_gaze_evidence_per_second(goals):
    """Under gaze_dt the gaze weighs by its time step: at 90 Hz with gaze_dt 1/30 every sample brings a
    third of kappa_gaze, exactly as kappa_gaze / 3 per sample does, and at 30 Hz all of it."""
    kw = dict(LIKELIHOOD, gaze_updates=True)
    fast = _looking(goals[0], 90.0, 0.3)
    per_second = _GoalEstimator(goals, **{**kw, "gaze_dt": 1 / 30}).run(fast)
    per_sample = _GoalEstimator(goals, **{**kw, "kappa_gaze": kw["kappa_gaze"] / 3}).run(fast)
    np.testing.assert_allclose([e.probs for e in per_second], [e.probs for e in per_sample], atol=1e-9)
    slow = _looking(goals[0], 30.0, 0.3)
    np.testing.assert_allclose([e.probs for e in _GoalEstimator(goals, **{**kw, "gaze_dt": 1 / 30}).run(slow)],
                               [e.probs for e in _GoalEstimator(goals, **kw).run(slow)], atol=1e-9)
    assert per_second[-1].state == "cylinder"


@pytest.mark.parametrize("params, fragment", [
    (dict(dwell=-1.0), "dwell must be a finite number >= 0, got -1.0"),
    (dict(dwell=float("nan")), "dwell must be a finite number >= 0, got nan"),
    (dict(hand_tau=float("inf")), "hand_tau must be a finite number >= 0, got inf"),
    (dict(preset="paper", dwell=5.0), "dwell needs emission='likelihood', got dwell=5.0 with emission='paper'"),
    (dict(gaze_dt=-0.01), "gaze_dt must be a finite number >= 0, got -0.01"),
    (dict(gaze_dt=float("nan")), "gaze_dt must be a finite number >= 0, got nan"),
    (dict(preset="paper", gaze_dt=0.02), "gaze_dt needs emission='likelihood', got gaze_dt=0.02 with emission='paper'"),
])
def test_dwell_hand_tau_and_gaze_dt_reject_bad_values(goals, params, fragment):
    with pytest.raises(InvalidInputError, match=fragment):
        _GoalEstimator(goals, **params)


def test_transition_dt_at_the_sample_interval_reproduces_per_update_transitions():
    from hair.bench.reaches import make_suite

    reach = next(r for r in make_suite(40, seed=2, human="ideal") if r.condition.gaze and r.condition.rate == 30)
    # Every sample updates (gaze_off_goals off: it would read a noisy head between goals as no gaze, and
    # a sample without an update makes the next transition span two intervals).
    plain = GoalEstimator(reach.goals, preset="hair", transition_dt=0.0, gaze_off_goals=0.0).run(reach.observations)
    timed = GoalEstimator(reach.goals, preset="hair", transition_dt=1 / 30, gaze_off_goals=0.0).run(reach.observations)
    np.testing.assert_allclose([e.probs for e in timed], [e.probs for e in plain], atol=1e-9)
    # Stated per 1/60 s, the same probabilities mean more change per 1/30 s sample.
    faster = GoalEstimator(reach.goals, preset="hair", transition_dt=1 / 60, gaze_off_goals=0.0).run(reach.observations)
    assert not np.allclose([e.probs for e in faster], [e.probs for e in plain], atol=1e-3)
    with pytest.raises(InvalidInputError, match="transition_dt must be a finite number >= 0"):
        GoalEstimator(reach.goals, transition_dt=-1.0)


@pytest.mark.parametrize("rate", [30, 60, 90])
def test_the_heading_gate_names_a_goal_the_head_lands_on_sooner_and_no_goal_it_sweeps_past(rate):
    # A 0.4 s minimum-jerk head turn from g0 to g5, across g1..g4 (8 cm apart), the hand at rest.
    from hair.bench.reaches import HEAD as SUITE_HEAD
    from hair.bench.reaches import REST as SUITE_REST
    from hair.bench.reaches import goal_layout

    goals = goal_layout("arc", 8, 0.08)
    start, end = (g.position - SUITE_HEAD for g in (goals[0], goals[5]))
    t = np.arange(0.0, 1.0, 1.0 / rate)
    s = np.clip((t - 0.3) / 0.4, 0.0, 1.0)[:, None]
    w = s ** 3 * (10 - 15 * s + 6 * s ** 2)
    forward = (1 - w) * start / np.linalg.norm(start) + w * end / np.linalg.norm(end)
    trace = [Observation(float(tt), SUITE_REST, SUITE_HEAD, f / np.linalg.norm(f)) for tt, f in zip(t, forward)]
    first = {}
    for name, kw in (("heading", {}), ("rest only", {"commit_heading": None})):
        states = [e.state for e in GoalEstimator(goals, preset="hair", **kw).run(trace)]
        assert not {"g1", "g2", "g3", "g4"} & set(states)  # swept past: never named
        first[name] = next(k for k, st in enumerate(states) if st == "g5")
    assert first["heading"] < first["rest only"]
    assert t[first["heading"]] <= 0.7 + 1e-9  # named by the time the head lands


