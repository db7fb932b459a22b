"""``hair tune`` and preset files: an Optuna study in SQLite that resumes and is shared, the best as a
preset file that ``--preset FILE`` loads everywhere a preset name goes."""

import sys

import numpy as np
import optuna
import pytest

from hair.bench.tune import TuneSpec, default_ranges, objective, parse_ranges, sources, tune, write_preset
from hair.cli import main
from hair.errors import InvalidInputError, UnknownNameError
from hair.estimation import GoalEstimator, resolve_params
from hair.estimation.presets import load_preset_file, preset_text
from hair.formats.trace import read_goals, read_trace
from hair.runner import run_scenario, write_run
from hair.scenario import load_scenario

SMALL = dict(n=120, jobs=1)


def _spec(tmp_path, **kw) -> TuneSpec:
    ranges = tuple(default_ranges(resolve_params("hair"), ["kappa", "commit_no_gaze"]))
    return TuneSpec(storage=str(tmp_path / "t.db"), study="s", ranges=ranges, **{**SMALL, **kw})


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper_test1")
    write_run(run_scenario(load_scenario("paper_test1"), seed=0, preset="paper", record=False), out)
    return out


def test_a_preset_file_gives_the_estimator_what_the_overrides_give(tmp_path, session):
    path = tmp_path / "p.toml"
    path.write_text(preset_text("hair", {"kappa": 3.25, "commit": None, "m": 4}, "a comment"))
    assert load_preset_file(path) == resolve_params("hair", kappa=3.25, commit=None, m=4)
    goals, trace = read_goals(session / "goals.json"), read_trace(session / "trace.csv")
    by_file = GoalEstimator(goals, preset=str(path)).run(trace)
    by_name = GoalEstimator(goals, preset="hair", kappa=3.25, commit=None, m=4).run(trace)
    assert [e.state for e in by_file] == [e.state for e in by_name]
    np.testing.assert_array_equal([e.probs for e in by_file], [e.probs for e in by_name])
    (tmp_path / "p.json").write_text('{"base": "paper", "params": {"alpha": 0.2}}')
    assert load_preset_file(tmp_path / "p.json") == resolve_params("paper", alpha=0.2)


@pytest.mark.parametrize("text, error, words", [
    ("base = 'hair'\n[params]\nkappa = ", InvalidInputError, "not valid TOML"),
    ("base = 'nope'\n", UnknownNameError, "unknown base preset 'nope'"),
    ("[params]\nkapa = 2.0\n", UnknownNameError, "kapa"),
    ("[params]\nkappa = -1.0\n", InvalidInputError, "kappa must be"),
    ("colour = 'red'\n", InvalidInputError, "unknown key(s) ['colour']"),
])
def test_a_broken_preset_file_is_refused_naming_the_file(tmp_path, text, error, words):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(error) as info:
        resolve_params(str(path))
    assert str(path) in str(info.value) and words in str(info.value)
    with pytest.raises(InvalidInputError, match="cannot read"):
        resolve_params(str(tmp_path / "missing.toml"))


def test_ranges_default_around_the_base_and_refuse_what_cannot_be_searched():
    base = resolve_params("hair")
    kappa, commit = default_ranges(base, ["kappa", "commit"])
    assert (kappa.low, kappa.high) == pytest.approx((base.kappa / 3, base.kappa * 3))
    assert commit.high == 0.99
    assert default_ranges(base, ["m"])[0].integer
    assert parse_ranges(["kappa=0.5:5"]) == {"kappa": (0.5, 5.0)}
    with pytest.raises(InvalidInputError, match="needs a range"):
        default_ranges(base, ["kappa_gaze", "gamma", "dwell_speed"])  # dwell_speed is inf in hair
    with pytest.raises(UnknownNameError, match="kapa"):
        default_ranges(base, ["kapa"])
    with pytest.raises(InvalidInputError, match="NAME=LOW:HIGH"):
        parse_ranges(["kappa=5"])
    with pytest.raises(InvalidInputError, match="0 < low < high"):
        default_ranges(base, [], {"kappa": (3.0, 1.0)})


@pytest.mark.slow
def test_a_study_starts_from_the_base_resumes_and_its_best_is_a_preset(tmp_path):
    spec = _spec(tmp_path)
    study = tune(spec, 3)
    assert len(study.trials) == 3
    base = resolve_params("hair")
    assert study.trials[0].params == {"kappa": base.kappa, "commit_no_gaze": base.commit_no_gaze}
    data = sources(spec, "tune")
    assert study.trials[0].value == pytest.approx(objective(spec, data, {})[0])  # the base preset itself
    assert set(study.trials[1].user_attrs) == set(data)
    again = tune(spec, 2)  # the same storage and name: resumed, not restarted
    assert len(again.trials) == 5 and again.best_value >= study.best_value
    path = write_preset(tmp_path / "best.toml", spec, again)
    assert load_preset_file(path) == resolve_params("hair", **again.best_params)
    assert objective(spec, data, dict(again.best_params))[0] == pytest.approx(again.best_value)


@pytest.mark.slow
def test_workers_share_one_study_and_draw_apart(tmp_path):
    study = tune(_spec(tmp_path), 4, workers=2)
    assert len(study.trials) == 4
    assert all(t.state == optuna.trial.TrialState.COMPLETE for t in study.trials)
    drawn = [tuple(sorted(t.params.items())) for t in study.trials[1:]]
    assert len(set(drawn)) == len(drawn)


def test_sessions_are_sources_and_the_held_out_part_is_scored_apart(tmp_path, session):
    spec = _spec(tmp_path, suite=False, sessions=((str(session),), (str(session), str(session))),
                 held_out=((str(session),),), reaches="both")
    tune_sources = sources(spec, "tune")
    assert list(tune_sources) == [f"sessions {session}", f"trials {session}", f"sessions {session} (+1)",
                                  f"trials {session} (+1)"]
    assert len(tune_sources[f"sessions {session}"]) == 3 and len(tune_sources[f"sessions {session} (+1)"]) == 6
    assert list(sources(spec, "held-out")) == [f"sessions {session}", f"trials {session}"]
    assert list(sources(_spec(tmp_path, suite=False, sessions=((str(session),),), reaches="trials"), "tune")) == [
        f"trials {session}"]
    with pytest.raises(InvalidInputError, match="no tuning data"):
        _spec(tmp_path, suite=False)
    with pytest.raises(InvalidInputError, match="reaches must be one of"):
        _spec(tmp_path, reaches="some")


def test_the_score_forgives_wrong_commits_up_to_the_allowed_share(tmp_path):
    row = {"final_accuracy": 0.9, "median_lock_fraction": 0.5, "wrong_commits": 0.05}
    assert _spec(tmp_path, wrong_allowed=0.03).score(row) == pytest.approx(0.4 - 10 * 0.02)
    assert _spec(tmp_path, wrong_allowed=0.0).score(row) == pytest.approx(0.4 - 10 * 0.05)
    nothing = {"final_accuracy": 0.0, "median_lock_fraction": 1.0, "wrong_commits": 0.0}
    assert _spec(tmp_path).score(row) > _spec(tmp_path).score(nothing)


@pytest.mark.slow
def test_hair_tune_writes_a_preset_that_hair_estimate_loads(tmp_path, session, capsys):
    out = tmp_path / "tuned.toml"
    args = ["tune", "--trials", "2", "--n", "120", "--jobs", "1", "--params", "kappa", "--storage",
            str(tmp_path / "t.db"), "-o", str(out), "--held-out", str(session)]
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "best: trial" in text and "held out" in text and f"sessions {session}" in text
    (name,) = optuna.get_all_study_names(storage=f"sqlite:///{tmp_path / 't.db'}")
    assert name.startswith("tuned-")  # the output's stem and a hash of what the study searched
    assert load_preset_file(out).kappa == pytest.approx(
        optuna.load_study(study_name=name, storage=f"sqlite:///{tmp_path / 't.db'}").best_params["kappa"])
    estimates = tmp_path / "estimates.csv"
    assert main(["estimate", str(session / "trace.csv"), "--goals", str(session / "goals.json"),
                 "--preset", str(out), "-o", str(estimates)]) == 0
    assert estimates.read_text().count("\n") > 100
    assert main(["tune", "--params", "kapa", "--storage", str(tmp_path / "t.db"), "-o", str(out)]) == 2
    assert main(["tune", "--storage", str(tmp_path / "no" / "t.db"), "-o", str(out)]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["tune", "--storage", str(out), "-o", str(tmp_path / "x.toml")]) == 2  # a file, not a database
    assert "cannot open the study" in capsys.readouterr().err
    pytest.importorskip("ray", reason="Ray is an optional extra, not installed here (pip install -e '.[test]')")
    assert main(["tune", "--backend", "ray", "--address", "127.0.0.1:1", "--trials", "1", "--n", "120", "--storage",
                 str(tmp_path / "r.db"), "-o", str(tmp_path / "r.toml")]) == 2
    assert "cannot reach Ray at 127.0.0.1:1" in capsys.readouterr().err


@pytest.mark.slow
def test_a_study_lives_beside_its_output_and_is_never_resumed_with_other_parameters(tmp_path, capsys, monkeypatch):
    """No tune.db in the current folder; another --params is another study; a named study made with
    other parameters is refused; -o into a folder not yet made works (the folder is made before the work)."""
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "new" / "tuned.toml"
    base = ["tune", "--trials", "1", "--n", "120", "--jobs", "1", "-o", str(out)]
    assert main([*base, "--params", "kappa"]) == 0
    assert out.exists() and (tmp_path / "new" / "tuned.db").exists() and not (tmp_path / "tune.db").exists()
    assert main([*base, "--params", "beta"]) == 0  # another parameter set: a second study beside the first
    names = optuna.get_all_study_names(storage=f"sqlite:///{tmp_path / 'new' / 'tuned.db'}")
    assert len(names) == 2
    capsys.readouterr()
    assert main([*base, "--params", "alpha", "--study", names[0]]) == 2
    assert "was made with other parameters" in capsys.readouterr().err


@pytest.mark.slow
def test_ray_workers_share_the_study(tmp_path):
    pytest.importorskip("ray", reason="Ray is an optional extra, not installed here (pip install -e '.[test]')")
    study = tune(_spec(tmp_path), 3, workers=2, backend="ray")
    assert len(study.trials) == 3 and all(t.state == optuna.trial.TrialState.COMPLETE for t in study.trials)
    assert len({tuple(sorted(t.params.items())) for t in study.trials[1:]}) == 2


def test_without_optuna_hair_tune_says_how_to_install_it(monkeypatch, capsys, tmp_path):
    """Optuna is the optional `scale` extra: a missing one is a one-line error before any work."""
    monkeypatch.setitem(sys.modules, "optuna", None)  # `import optuna` now raises ImportError
    assert main(["tune", "--trials", "1", "-o", str(tmp_path / "t.toml")]) == 2
    assert "pip install -e '.[scale]'" in capsys.readouterr().err
    assert not (tmp_path / "t.toml").exists()
