"""The batch estimator (compiled) equals the per-sample path, trace for trace, for every preset."""

import itertools
import math

import numpy as np
import pytest

from hair.bench import quality
from hair.bench.reaches import make_suite
from hair.errors import InvalidInputError
from hair.estimation import PRESETS, GoalEstimator, resolve_params
from hair.estimation.batch import run_batch
from hair.types import Goal, Observation


@pytest.fixture(scope="module")
def traces():
    """One-hand reaches of the suite (3 to 8 goals, 20 to 90 Hz, noise, pauses, with and without gaze),
    plus hand-made ones: tracking lost and regained, one goal, twelve goals, a gaze that comes and goes."""
    suite = [r for r in make_suite(160, 3) if r.observations[0].left_hand is None]
    out = [(r.goals, r.observations) for r in suite]
    goals = (Goal("a", (0.5, 0.2, 0.8)), Goal("b", (0.5, -0.2, 0.8)))
    rng = np.random.default_rng(1)
    obs = []
    for k in range(120):
        t = k / 30
        hand = None if 40 <= k < 55 else np.array([0.1 + 0.003 * k, 0.002 * k, 0.8]) + rng.normal(0, 0.003, 3)
        seen = k % 17 > 3
        obs.append(Observation(t, hand, np.zeros(3) + [0, 0, 1.6] if seen else None,
                               np.array([1.0, 0.1 * np.sin(k / 9), -0.5]) if seen else None))
    out.append((goals, tuple(obs)))
    out.append((goals[:1], tuple(obs[:60])))
    many = tuple(Goal(f"g{j}", (0.5 + 0.1 * (j % 4), -0.3 + 0.2 * (j // 4), 0.8)) for j in range(12))
    out.append((many, tuple(obs)))  # more goals than the suite's eight (the per-sample path's validation goes vectorised)
    return out


def _tiny_steps(obs) -> bool:
    """Whether the hand makes a step of under a micrometre somewhere (but moves): there the paper's
    validation divides by a span of that size, and the per-sample path (math.hypot) and any numpy form
    part after the ninth digit (run() too, by up to 4e-8)."""
    hands = [o.hand for o in obs]
    return any(a is not None and b is not None and 0.0 < float(np.linalg.norm(a - b)) < 1e-6
               for a, b in itertools.pairwise(hands))


def _reference(goals, obs, preset, params):
    est = GoalEstimator(goals, preset, **params)
    return [est.update(o) for o in obs]


@pytest.mark.slow
@pytest.mark.parametrize("preset, params", [
    ("paper", {}), ("hair", {}), ("unity", {}),
    ("hair", {"decoder": "viterbi", "validation": "sphere"}),
    ("hair", {"commit": None, "commit_no_gaze": None, "transition_dt": 0.0, "gaze_dt": 0.0, "hand_tau": 0.0}),
    ("hair", {"commit_fixation": None, "commit_heading": 0.5, "m": 1, "phi_mode": "mean", "smooth": 3}),
    ("paper", {"min_step": 0.02, "beta_per_goal": True, "transpose_T": True}),
    ("hair", {"kappa_dir": 5.0, "dir_window": 0.3, "dir_min_m": 0.03}),
    ("hair", {"kappa_dir": 20.0, "dir_planar": True, "dir_min_m": 0.0}),
    ("hair", {"kappa_origin": 300.0, "origin_cap": math.inf, "origin_min_m": 0.0, "origin_with_gaze": True}),
    ("hair", {"kappa_origin": 50.0, "origin_speed": 0.3, "dir_planar": True, "kappa_dir": 0.0}),
    ("hair", {"first_transition": True}),
    ("paper", {"first_transition": True}),
    ("hair", {"dwell_speed": 0.2}),
    ("hair", {"dwell_speed": 0.05, "hand_tau": 0.0, "dwell": 80.0}),
])
def test_the_batch_equals_the_per_sample_path(traces, preset, params):
    results = run_batch(traces, preset, **params)
    assert len(results) == len(traces)
    exact = resolve_params(preset, **params).min_step > 0
    compared = 0
    for (goals, obs), result in zip(traces, results):
        if not exact and _tiny_steps(obs):
            continue
        compared += 1
        ref = _reference(goals, obs, preset, params)
        assert result.labels == (*[g.id for g in goals], "unknown", "irrational")
        np.testing.assert_allclose(result.probs, [e.probs for e in ref], atol=1e-9, rtol=0)
        assert result.state_names == [e.state for e in ref]
        assert result.updated.tolist() == [e.updated for e in ref]
    assert compared >= 0.8 * len(traces)


def test_where_the_steps_are_tiny_the_batch_agrees_to_1e7(traces):
    """Under a micrometre the paper's validation divides by the step's span: the two forms part after the
    ninth digit (by up to 5e-8 on the suite), and report the same states."""
    tiny = [tr for tr in traces if _tiny_steps(tr[1])]
    assert tiny  # the suite's pauses make them
    for preset in ("paper", "unity"):
        for (goals, obs), result in zip(tiny, run_batch(tiny, preset)):
            ref = _reference(goals, obs, preset, {})
            np.testing.assert_allclose(result.probs, [e.probs for e in ref], atol=1e-7, rtol=0)
            assert result.state_names == [e.state for e in ref]


def test_traces_without_goals_or_samples_run_alone(traces):
    goals, obs = traces[-3]  # the hand-made two-goal trace
    empty = ((), obs[:10])
    short = (goals, ())
    out = run_batch([empty, short, traces[0]], "hair")
    assert out[0].probs.shape == (10, 2) and set(out[0].state_names) == {"unknown"}
    assert out[1].probs.shape == (0, 4)
    ref = _reference(*traces[0], "hair", {})
    assert out[2].state_names == [e.state for e in ref]
    with pytest.raises(InvalidInputError, match="not an Observation"):
        run_batch([(goals, (obs[0], "x"))])


@pytest.mark.slow
def test_the_quality_benchmark_gives_the_same_rows_batched_or_not(traces, monkeypatch):
    reaches = make_suite(120, 5, "held-out")
    entries = [quality.ESTIMATORS[name] for name in ("hair", "paper", "unity", "cost_inference")]
    monkeypatch.setattr(quality, "BATCH", False)
    alone = quality.evaluate(reaches, entries)
    monkeypatch.setattr(quality, "BATCH", True)
    assert quality.evaluate(reaches, entries) == alone
    assert quality.evaluate(reaches, entries, jobs=2) == alone


def test_every_preset_is_covered():
    assert set(PRESETS) == {"paper", "hair", "unity"}  # a new preset needs a row in the equality test


_VARIANTS = {"decoder": ["forward", "viterbi"], "validation": ["circle", "sphere"], "emission": ["paper", "likelihood"],
             "phi_mode": ["max", "mean"], "m": [1, 3, 10], "smooth": [0, 3], "gaze_updates": [True, False],
             "commit": [None, 0.7, 0.9], "commit_no_gaze": [None, 0.8], "commit_fixation": [None, 0.6],
             "commit_heading": [None, 0.55], "transition_dt": [0.0, 0.03], "hand_tau": [0.0, 0.02],
             "min_step": [0.01, 0.05], "kappa_near": [0.0, 0.5], "dwell": [0.0, 20.0], "gaze_off_goals": [0.0, 0.1],
             "gaze_cone": [0.0, 0.1], "transpose_T": [False, True], "beta": [0.02, 0.1], "kappa_dir": [0.0, 3.0],
             "dir_window": [0.2, 0.5], "dir_min_m": [0.0, 0.04], "dir_planar": [False, True],
             "kappa_origin": [0.0, 100.0], "origin_speed": [0.05, 0.2], "origin_min_m": [0.0, 0.03],
             "origin_cap": [2.0, math.inf], "origin_with_gaze": [False, True], "first_transition": [False, True],
             "dwell_speed": [math.inf, 0.15]}


@pytest.mark.parametrize("seed", range(12))
def test_the_batch_equals_the_per_sample_path_for_random_parameter_combinations(traces, seed):
    """Seeded draws over every switch the compiled form reads (min_step > 0: no ill-conditioned steps)."""
    rng = np.random.default_rng(seed)
    while True:  # draw until the combination is a valid one (some switches exclude others)
        params = {k: v[rng.integers(len(v))] for k, v in _VARIANTS.items()}
        try:
            resolve_params("hair", **params)
            break
        except InvalidInputError:
            continue
    some = traces[::6]
    for (goals, obs), result in zip(some, run_batch(some, "hair", **params)):
        ref = _reference(goals, obs, "hair", params)
        np.testing.assert_allclose(result.probs, [e.probs for e in ref], atol=1e-9, rtol=0)
        assert result.state_names == [e.state for e in ref]
        assert result.updated.tolist() == [e.updated for e in ref]


def test_a_changed_parameter_layout_drops_the_stale_compiled_kernels(tmp_path, monkeypatch):
    """numba freezes the parameter indices a cached kernel read; a new parameter moves them without
    touching the kernel's file, so its cache must go."""
    from hair.estimation import compiled

    cache = tmp_path / "__pycache__"
    cache.mkdir()
    stale = cache / "batch_kernel.run_trace-1.py311.nbi"
    stale.write_text("x")
    (cache / "kernel_layout.txt").write_text("an older layout")
    monkeypatch.setattr(compiled, "__file__", str(tmp_path / "compiled.py"))
    compiled._drop_stale_caches()
    assert not stale.exists()
    stale.write_text("x")
    compiled._drop_stale_caches()  # the same layout: the cache stays
    assert stale.exists()
