"""The reach suite and the quality benchmark."""

import numpy as np
import pytest

from hair.bench.quality import ESTIMATORS, Entry, best_threshold, evaluate, summarise
from hair.bench.reaches import TUNE, goal_layout, make_suite
from hair.errors import InvalidInputError, UnknownNameError


def test_the_suite_is_reproducible_for_a_seed():
    a, b = make_suite(40, seed=3), make_suite(40, seed=3)
    assert [r.condition for r in a] == [r.condition for r in b]
    np.testing.assert_array_equal(a[7].observations[5].hand, b[7].observations[5].hand)
    c = make_suite(40, seed=4)
    assert [r.condition for r in a] != [r.condition for r in c]


@pytest.mark.slow
def test_the_split_is_by_condition_and_covers_the_grid():
    suite = make_suite(1200)
    assert len(suite) >= 1000
    tune = [r for r in suite if r.condition.split == "tune"]
    assert {(r.condition.layout, r.condition.rate) for r in tune} == TUNE
    held = make_suite(1200, split="held-out")
    assert not {(r.condition.layout, r.condition.rate) for r in held} & TUNE
    assert {r.condition.goals for r in suite} == {3, 4, 6, 8}
    assert {r.condition.spacing for r in suite} == {0.08, 0.15, 0.25, 0.40}
    assert {r.condition.gaze for r in suite} == {True, False}
    assert any(r.condition.pause for r in suite) and any(r.condition.curved for r in suite)
    with pytest.raises(InvalidInputError, match="split"):
        make_suite(10, split="test")


def test_layouts_space_neighbours_as_asked():
    for layout in ("arc", "table"):
        pts = np.array([g.position for g in goal_layout(layout, 4, 0.15)])
        nearest = min(np.linalg.norm(pts[i] - pts[j]) for i in range(4) for j in range(i))
        assert nearest == pytest.approx(0.15, abs=1e-9)


def test_every_ideal_reach_starts_at_rest_and_ends_at_its_goal():
    for reach in make_suite(30, seed=1, human="ideal"):
        if reach.condition.noise:
            continue
        goal = next(g for g in reach.goals if g.id == reach.truth)
        np.testing.assert_allclose(reach.observations[-1].hand, goal.position, atol=1e-9)
        np.testing.assert_allclose(reach.observations[0].hand, reach.observations[reach.start - 1].hand)


def test_summaries_compute_the_three_measures():
    rows = [
        {"estimator": "x", "threshold": None, "final_correct": True, "lock_fraction": 0.2, "wrong_commit": False, "gaze": "gaze"},
        {"estimator": "x", "threshold": None, "final_correct": False, "lock_fraction": 1.0, "wrong_commit": True, "gaze": "no gaze"},
        {"estimator": "x", "threshold": None, "final_correct": True, "lock_fraction": 0.4, "wrong_commit": False, "gaze": "gaze"},
    ]
    (overall,) = summarise(rows)
    assert overall["final_accuracy"] == pytest.approx(2 / 3)
    assert overall["median_lock_fraction"] == 0.4
    assert overall["mean_lock_fraction"] == pytest.approx(sum(r["lock_fraction"] for r in rows) / len(rows))
    assert overall["wrong_commits"] == pytest.approx(1 / 3)
    by_gaze = {r["group"]: r for r in summarise(rows, by="gaze")}
    assert by_gaze["gaze"]["final_accuracy"] == 1.0 and by_gaze["no gaze"]["wrong_commits"] == 1.0


def test_evaluate_runs_hmm_presets_and_peers_at_each_threshold():
    suite = make_suite(12, seed=5)
    rows = evaluate(suite, [ESTIMATORS["paper"], ESTIMATORS["cost_inference"]])
    labels = {(r["estimator"], r["threshold"]) for r in rows}
    assert labels == {("paper", None), ("cost_inference", 0.5), ("cost_inference", 0.7), ("cost_inference", 0.9)}
    best = best_threshold(summarise(rows))
    assert set(best) == {"paper", "cost_inference"}


def test_unknown_estimator_names_list_the_estimators():
    from hair.bench.quality import resolve
    from hair.errors import UnknownNameError

    with pytest.raises(UnknownNameError, match="estimators: "):
        resolve(["oracle"])
    assert isinstance(resolve(["hair"])[0], Entry)


def test_head_to_head_compares_against_each_best_threshold():
    from hair.bench.verdicts import head_to_head

    def row(name, acc, lock, wrong):
        return {"estimator": name, "group": "all", "reaches": 10, "final_accuracy": acc,
                "median_lock_fraction": lock, "wrong_commits": wrong}

    summary = [row("hair", 0.99, 0.2, 0.01), row("peer@0.5", 0.9, 0.1, 0.3), row("peer@0.9", 0.5, 0.5, 0.0),
               row("other", 0.5, 0.2, 0.02), row("clean", 0.6, 1.0, 0.01)]
    verdicts = head_to_head(summary)
    # peer's best threshold by the tuning score is 0.9 (0.5 - 0.5 - 0 beats 0.9 - 0.1 - 1.2).
    assert verdicts == {
        "peer@0.9": {"final_accuracy": "better", "median_lock_fraction": "better", "wrong_commits": "worse"},
        "other": {"final_accuracy": "better", "median_lock_fraction": "tie", "wrong_commits": "better"},
        "clean": {"final_accuracy": "better", "median_lock_fraction": "better", "wrong_commits": "tie"},
    }
    # A tie at a measure's best possible value (no wrong commit for either) is "best": nothing beats it.
    summary[0] = row("hair", 0.99, 0.2, 0.0)
    assert head_to_head(summary)["peer@0.9"]["wrong_commits"] == "best"
    assert head_to_head(summary)["clean"]["wrong_commits"] == "better"
    # Exactly, not as printed: one wrong commit in 2,500 reaches prints as 0.000 but is a tie, not "best".
    summary[0] = row("hair", 0.99, 0.2, 0.0004)
    assert head_to_head(summary)["peer@0.9"]["wrong_commits"] == "tie"
    with pytest.raises(UnknownNameError, match="no estimator 'oracle'"):
        head_to_head(summary, name="oracle")


def _reach_rows(name, correct, locks, wrong, threshold=None):
    return [{"estimator": name, "threshold": threshold, "reach": k, "final_correct": c, "lock_fraction": f,
             "wrong_commit": w} for k, (c, f, w) in enumerate(zip(correct, locks, wrong))]


def test_paired_bootstrap_tells_a_real_difference_from_chance():
    from hair.bench.verdicts import paired_bootstrap, significant

    n = 200
    sure = _reach_rows("a", [True] * n, [0.1] * n, [False] * n)
    # b is wrong at the end of every reach, locks later and commits wrongly in half of them.
    bad = _reach_rows("b", [False] * n, [0.5] * n, [k % 2 == 0 for k in range(n)], threshold=0.7)
    rows = sure + bad
    diff, lo, hi = paired_bootstrap(rows, "a", "b@0.7", "final_accuracy")
    assert (diff, lo, hi) == (1.0, 1.0, 1.0)
    diff, lo, hi = paired_bootstrap(rows, "a", "b@0.7", "median_lock_fraction")
    assert diff == pytest.approx(-0.4) and hi < 0
    assert significant(rows, "a", "b@0.7", "median_lock_fraction", -1.0) == "better"
    assert significant(rows, "b@0.7", "a", "wrong_commits", -1.0) == "worse"
    # One reach in 200 apart is within noise, in either direction.
    near = _reach_rows("c", [k != 3 for k in range(n)], [0.1] * n, [False] * n)
    diff, lo, hi = paired_bootstrap(sure + near, "a", "c", "final_accuracy")
    assert diff == pytest.approx(1 / n) and lo <= 0 <= hi
    assert significant(sure + near, "a", "c", "final_accuracy", 1.0) == "within noise"
    # Three reaches that all agree are too few to tell anything from chance, though the bootstrap's
    # interval excludes 0.
    few = sure[:3] + bad[:3]
    _, lo, hi = paired_bootstrap(few, "a", "b@0.7", "final_accuracy")
    assert lo > 0 and significant(few, "a", "b@0.7", "final_accuracy", 1.0) == "too few reaches to call"
    # The same resamples for both: identical estimators differ by exactly 0.
    twin = _reach_rows("d", [True] * n, [0.1] * n, [False] * n)
    assert paired_bootstrap(sure + twin, "a", "d", "median_lock_fraction") == (0.0, 0.0, 0.0)


def test_paired_bootstrap_rejects_bad_arguments():
    from hair.bench.verdicts import paired_bootstrap

    rows = _reach_rows("a", [True] * 5, [0.1] * 5, [False] * 5) + _reach_rows("b", [True] * 5, [0.2] * 5, [False] * 5)
    with pytest.raises(UnknownNameError, match="unknown measure 'speed'"):
        paired_bootstrap(rows, "a", "b", "speed")
    with pytest.raises(UnknownNameError, match="no estimator 'z'.*estimators: \\['a', 'b'\\]"):
        paired_bootstrap(rows, "a", "z", "final_accuracy")
    with pytest.raises(InvalidInputError, match="n_boot must be an integer >= 1, got 0"):
        paired_bootstrap(rows, "a", "b", "final_accuracy", n_boot=0)
    with pytest.raises(InvalidInputError, match="level must lie in"):
        paired_bootstrap(rows, "a", "b", "final_accuracy", level=1.5)


def test_evaluate_gives_the_same_rows_in_worker_processes():
    suite = make_suite(16, seed=6)
    entries = [ESTIMATORS["hair"], ESTIMATORS["angle_filter_gaze"]]
    serial = evaluate(suite, entries)
    assert evaluate(suite, entries, jobs=2) == serial
    assert [r["reach"] for r in serial] == sorted(r["reach"] for r in serial)
    with pytest.raises(InvalidInputError, match="jobs must be an integer >= 1, got 0"):
        evaluate(suite, entries, jobs=0)


def test_suites_pool_over_seeds():
    from hair.bench.reaches import make_suites, parse_seeds

    assert parse_seeds("0-3") == [0, 1, 2, 3] and parse_seeds("2, 5") == [2, 5] and parse_seeds("7") == [7]
    for bad in ("x", "1,1", "", "0-x"):
        with pytest.raises(InvalidInputError, match="seeds must"):
            parse_seeds(bad)
    pooled = make_suites(30, [1, 2], split="tune")
    parts = make_suite(30, 1, split="tune"), make_suite(30, 2, split="tune")
    assert [r.condition for r in pooled] == [r.condition for r in parts[0] + parts[1]]


@pytest.mark.slow
def test_bench_reach_draws_one_reach_with_the_benchmarks_own_figures(tmp_path, capsys):
    from PIL import Image

    from hair.bench.reach_plot import pick, plot_reach, run, scores
    from hair.cli import main

    suite = make_suite(30, seed=5, split="held-out")
    entries = [ESTIMATORS["hair"], ESTIMATORS["cost_inference"]]
    rows = evaluate(suite, entries)
    k = 4
    # The same reach and the same lock fractions as the benchmark's per-reach rows of that index.
    for entry in entries:
        for thr, (lock, wrong) in scores(entry, pick(suite, k)).items():
            row = next(r for r in rows if r["reach"] == k and r["estimator"] == entry.name and r["threshold"] == thr)
            assert (lock, wrong) == (row["lock_fraction"], row["wrong_commit"])
    out = tmp_path / "reach.png"
    assert main(["bench", "reach", str(k), "--n", "30", "--seed", "5", "--estimators", "hair,cost_inference",
                 "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert f"reach {k} of {len(suite)} (held-out): truth {suite[k].truth}" in printed
    assert "cost_inference@0.9" in printed and f"wrote {out}" in printed
    with Image.open(out) as image:
        assert image.size[0] > 600 and image.size[1] > 400
    # One run gives what the plot draws and what the benchmark scored: the probabilities of the
    # estimator's own run, the HMM's rows summing to one over goals, unknown and irrational.
    one = run(entries[0], pick(suite, k))
    probs, names = entries[0].probabilities(suite[k].goals, suite[k].observations)
    np.testing.assert_array_equal(one.probs, probs)
    assert one.names == names == [*(g.id for g in suite[k].goals), "unknown", "irrational"]
    np.testing.assert_allclose(one.probs.sum(axis=1), 1.0)
    with pytest.raises(InvalidInputError, match="1 runs for 2 estimators"):
        plot_reach(suite[k], entries, tmp_path / "bad.png", runs=[one])
    # An index outside the reaches is a clear error naming the range.
    assert main(["bench", "reach", "30", "--n", "30", "--seed", "5", "-o", str(out)]) == 2
    assert f"reach index must be an integer in [0, {len(suite) - 1}], got 30" in capsys.readouterr().err


def test_variants_are_estimators_with_parameters_changed(tmp_path, capsys):
    from hair.bench.quality import variant
    from hair.cli import main

    fast = variant("fast=hair:commit=0.7,kappa_gaze=300")
    assert (fast.name, fast.preset) == ("fast", "hair")
    assert fast.params["commit"] == 0.7 and fast.params["kappa_gaze"] == 300.0
    sharp = variant("sharp=gaze_only:kappa=600")
    assert (sharp.peer, sharp.params) == ("gaze_only", {"kappa": 600.0})
    # A peer's tuned parameters are kept unless changed.
    cost = variant("c=cost_inference:beta=10")
    assert cost.params == {**ESTIMATORS["cost_inference"].params, "beta": 10.0}
    # The variant runs what it says: the same states as the preset given those parameters.
    suite = make_suite(12, seed=2)
    same = Entry("x", preset="hair", params={"commit": 0.7, "kappa_gaze": 300.0})
    assert [fast.timeline(r.goals, r.observations) for r in suite] == [same.timeline(r.goals, r.observations) for r in suite]
    for spec, error, fragment in [
        ("fast", InvalidInputError, "NAME=BASE"),
        ("hair=paper", InvalidInputError, "is taken"),
        ("x=oracle", UnknownNameError, "unknown estimator 'oracle'"),
        ("x=hair:gama=0.1", UnknownNameError, "unknown estimator parameter"),
        ("x=hair:commit=2", InvalidInputError, "commit must be None or a probability"),
        ("x=gaze_only:tau=1", UnknownNameError, "gaze_only has no parameter among \\['tau'\\]"),
        ("x=gaze_only:kappa=big", InvalidInputError, "kappa must be a number, got 'big'"),
        ("x=gaze_only:kappa", InvalidInputError, "must look like K=V"),
    ]:
        with pytest.raises(error, match=fragment):
            variant(spec)
    assert main(["bench", "quality", "--n", "30", "--seed", "5", "--estimators", "hair", "--variant",
                 "fast=hair:commit=0.7", "--out", str(tmp_path), "--quiet", "--jobs", "1"]) == 0
    assert "vs fast" in capsys.readouterr().out
    assert main(["bench", "quality", "--n", "30", "--estimators", "hair", "--variant", "fast=hair",
                 "--variant", "fast=paper", "--out", str(tmp_path), "--quiet"]) == 2
    assert "estimator names must differ" in capsys.readouterr().err


def test_verdicts_are_library_calls_without_the_command_line():
    from hair.bench.quality import ESTIMATORS, evaluate, summarise
    from hair.bench.verdicts import verdicts_against

    suite = make_suite(40, seed=7, human="ideal")
    rows = evaluate(suite, [ESTIMATORS["hair"], ESTIMATORS["nearest_goal"]])
    (v,) = verdicts_against(rows, summarise(rows), len(suite))
    assert v.against.startswith("nearest_goal@") and set(v.verdicts) == {"final_accuracy", "median_lock_fraction",
                                                                           "wrong_commits"}
    assert all(lo <= hi for lo, hi in v.intervals.values())
    assert len(v.rows()) == 3 and v.rows()[0]["hair"] == v.mine[v.rows()[0]["measure"]]
    assert v.summary().startswith(("better on", "not better on"))


def test_the_tradeoff_figure_shades_a_target_corner_where_asked(tmp_path):
    from PIL import Image

    from hair.bench.quality_plots import plot_tradeoff

    rows = [{"estimator": e, "group": "all", "final_accuracy": a, "median_lock_fraction": lk, "wrong_commits": w}
            for e, a, lk, w in (("hair", 0.9, 0.6, 0.2), ("nearest_goal@0.5", 1.0, 0.4, 0.6),
                                ("nearest_goal@0.9", 0.6, 0.7, 0.4))]
    plain = np.asarray(Image.open(plot_tradeoff(rows, tmp_path / "a.png")).convert("RGB"), float)
    shaded = np.asarray(Image.open(plot_tradeoff(rows, tmp_path / "b.png", target=(0.35, 0.03))).convert("RGB"), float)
    assert plain.shape == shaded.shape
    greener = (shaded[..., 1] - shaded[..., 0]) - (plain[..., 1] - plain[..., 0])
    assert (greener > 10).sum() > 1000  # a green corner of some thousand pixels, and nothing else greener
