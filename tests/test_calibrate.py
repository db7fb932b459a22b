"""Calibration: hair calibrate fits a preset to recordings and scores it held out; bench quality
--calibrate fits every estimator the same way."""

import subprocess
import sys
import tomllib

import numpy as np
import pytest
from helpers import arc_goals, write_reach_session

from hair.bench.calibrate import PEER_THRESHOLD, CalibrationSpec, calibrate, calibrated_rows, folds, space
from hair.bench.quality import ESTIMATORS, preset_entry, variant
from hair.bench.sessions import load_sessions
from hair.errors import InvalidInputError, UnknownNameError

pytest.importorskip("optuna")


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    return write_reach_session(tmp_path_factory.mktemp("cal") / "session-1", arc_goals(3, spread_deg=40.0), 16)


def test_folds_cover_every_reach_once_and_are_seeded():
    parts = folds(23, 4, seed=3)
    assert sorted(np.concatenate(parts).tolist()) == list(range(23)) and {len(p) for p in parts} <= {5, 6}
    assert all((a == b).all() for a, b in zip(parts, folds(23, 4, seed=3)))
    assert any((a != b).any() for a, b in zip(parts, folds(23, 4, seed=4)) if len(a) == len(b))


def test_the_space_is_a_presets_terms_or_a_peers_parameters_and_threshold():
    spec = CalibrationSpec()
    assert [r.name for r in space(ESTIMATORS["hair"], spec)] == list(spec.params)
    assert [r.name for r in space(ESTIMATORS["paper"], spec)] == ["alpha", "beta", "gamma", "delta", "phi_threshold", "m"]
    peer = space(ESTIMATORS["nearest_goal"], spec)
    assert [r.name for r in peer] == ["tau", "threshold"] and peer[-1] == PEER_THRESHOLD


def test_calibrate_scores_each_reach_held_out_and_is_deterministic(session):
    reaches = load_sessions([session])
    spec = CalibrationSpec(folds=2, trials=6, params=("commit", "min_step"))
    a, b = calibrate(spec, reaches, say=lambda _: None), calibrate(spec, reaches, say=lambda _: None)
    assert a.params == b.params and set(a.params) == {"commit", "min_step"}
    assert a.reaches == 16 and set(a.held_out) == {"default", "calibrated"} and len(a.fold_params) == 2
    for measure, (diff, lo, hi) in a.intervals.items():
        assert lo <= diff <= hi, measure
    ranges = {r.name: r for r in space(ESTIMATORS["hair"], spec)}
    assert all(ranges[k].low <= v <= ranges[k].high for k, v in a.params.items())


def test_too_few_reaches_or_an_unknown_parameter_is_refused(session):
    reaches = load_sessions([session])
    with pytest.raises(InvalidInputError, match="4 labelled reach.*at least 10 needed"):
        calibrate(CalibrationSpec(trials=2), reaches[:4], say=lambda _: None)
    with pytest.raises(UnknownNameError, match="unknown estimator parameter.*'kapa'"):
        CalibrationSpec(params=("kapa",))
    with pytest.raises(InvalidInputError, match="folds must be an integer in \\[2, 10\\]"):
        CalibrationSpec(folds=1)


def test_every_estimator_is_calibrated_the_same_way_and_scores_each_reach_once(session):
    reaches = load_sessions([session])
    entries = [ESTIMATORS["hair"], ESTIMATORS["nearest_goal"]]
    rows = calibrated_rows(entries, reaches, 8, CalibrationSpec(trials=4, params=("commit",)))
    for name in ("hair", "nearest_goal"):
        mine = [r for r in rows if r["estimator"] == name]
        assert sorted(r["reach"] for r in mine) == list(range(len(reaches)))
        assert all(r["threshold"] is None for r in mine)


@pytest.mark.slow
def test_hair_calibrate_writes_a_preset_every_command_loads(tmp_path, session):
    out = tmp_path / "cell.toml"
    done = subprocess.run([sys.executable, "-m", "hair.cli", "calibrate", str(session.parent), "-o", str(out),
                           "--trials", "5", "--folds", "2", "--params", "commit,kappa"],
                          capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    assert "held out (16 reaches, 2-fold" in done.stdout and "calibrated - default" in done.stdout
    assert "fold 1/2 (8 reaches): trial 5/5" in done.stderr  # progress, as on a terminal
    preset = tomllib.loads(out.read_text())
    assert preset["base"] == "hair" and set(preset["params"]) == {"commit", "kappa"}
    entry = variant(f"mine={out}")
    assert entry.preset == str(out) and preset_entry("cell", str(out)).preset == str(out)
    estimate = subprocess.run([sys.executable, "-m", "hair.cli", "estimate", str(session / "trace.csv"), "--goals",
                               str(session / "goals.json"), "--preset", str(out), "-o", str(tmp_path / "e.csv")],
                              capture_output=True, text=True, check=False)
    assert estimate.returncode == 0, estimate.stderr


@pytest.mark.slow
@pytest.mark.parametrize("argv, message", [
    (["--params", "kapa"], "unknown estimator parameter"),
    (["--base", "nope"], "nope"),
    ([], "at least 10 needed"),
])
def test_a_bad_calibration_is_one_line_exit_2_and_writes_nothing(tmp_path, argv, message):
    few = write_reach_session(tmp_path / "few", arc_goals(3, spread_deg=40.0), 4)
    out = tmp_path / "x.toml"
    done = subprocess.run([sys.executable, "-m", "hair.cli", "calibrate", str(few), "-o", str(out), "--trials", "2",
                           *argv], capture_output=True, text=True, check=False)
    assert done.returncode == 2 and message in done.stderr and len(done.stderr.strip().splitlines()) <= 2, done.stderr
    assert not out.exists()


def test_a_recording_hair_cannot_read_is_named(tmp_path):
    from hair.errors import TraceFormatError
    from hair.importers.recordings import recorded_sessions

    odd = tmp_path / "notes.txt"
    odd.write_text("hello\n")
    with pytest.raises(TraceFormatError, match="notes.txt: not a recording hair reads"):
        recorded_sessions([odd], tmp_path / "work")
    with pytest.raises(TraceFormatError, match="missing.csv: no such recording"):
        recorded_sessions([tmp_path / "missing.csv"], tmp_path / "work")


def test_a_preset_file_with_an_unknown_parameter_is_refused_as_a_variant(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('base = "hair"\n\n[params]\nkapa = 1.0\n')
    with pytest.raises(UnknownNameError, match="kapa"):
        variant(f"mine={bad}")
