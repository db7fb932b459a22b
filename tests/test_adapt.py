"""Online adaptation: the estimator re-tunes itself between reaches, on the reaches it saw end at a goal."""

import csv
import subprocess
import sys
import tomllib

import numpy as np
import pytest
from helpers import arc_goals, write_reach_session

from hair.bench.adapt import AdaptiveEstimator, AdaptOptions
from hair.bench.calibrate import CalibrationSpec
from hair.errors import InvalidInputError
from hair.estimation import GoalEstimator
from hair.estimation.metrics import score_reaches
from hair.formats.trace import read_goals, read_reaches, read_trace

pytest.importorskip("optuna")

CRIPPLED = {"commit": 0.99, "commit_no_gaze": 0.99}  # a preset that hardly ever names a goal
OPTIONS = AdaptOptions(spec=CalibrationSpec(trials=20, params=("commit", "commit_no_gaze")))


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    folder = write_reach_session(tmp_path_factory.mktemp("adapt") / "s", arc_goals(3, spread_deg=25.0), 40, seed=3)
    return folder, read_trace(folder / "trace.csv"), read_goals(folder / "goals.json"), read_reaches(folder / "reaches.csv")


def test_before_its_first_tuning_it_is_the_preset_sample_for_sample(session):
    _, obs, goals, _ = session
    short = [o for o in obs if o.t < 20.0]  # some 9 reaches: fewer than min_reaches
    adaptive = AdaptiveEstimator(goals, "hair", options=OPTIONS)
    mine, theirs = adaptive.run(short), GoalEstimator(goals, "hair").run(short)
    assert not adaptive.changes and set(adaptive.versions) == {0}
    assert all(a.state == b.state and np.allclose(a.probs, b.probs) for a, b in zip(mine, theirs))


def test_a_poor_preset_is_re_tuned_between_reaches_and_later_reaches_lock_earlier(session):
    _, obs, goals, labelled = session
    adaptive = AdaptiveEstimator(goals, "hair", CRIPPLED, options=OPTIONS)
    estimates = adaptive.run(obs)
    assert adaptive.changes, "no change of parameters"
    change = adaptive.changes[0]
    assert change.reaches >= OPTIONS.min_reaches and change.score_after >= change.score_before + OPTIONS.margin
    k = next(i for i, o in enumerate(obs) if o.t >= change.t)
    assert np.linalg.norm(np.asarray(obs[k].hand) - np.asarray(obs[k - 1].hand)) / (obs[k].t - obs[k - 1].t) < 0.05
    assert adaptive.versions[k] == 0 and adaptive.versions[k + 1] == 1  # the change comes after that sample
    preset = GoalEstimator(goals, "hair", **CRIPPLED).run(obs)
    later = [r for r in labelled if r.t_start > change.t]
    points, hands = np.array([g.position for g in goals]), [o.hand for o in obs]

    def lock(es):
        return np.median([r["lock_fraction"] for r in score_reaches([e.t for e in es], [e.state for e in es], later,
                                                                       hands, points)])
    assert lock(estimates) < lock(preset)
    again = AdaptiveEstimator(goals, "hair", CRIPPLED, options=OPTIONS)
    again.run(obs)
    assert again.changes == adaptive.changes  # deterministic: the same samples, the same changes


@pytest.mark.parametrize("field, value", [("min_reaches", 2), ("every", 0), ("margin", -1.0), ("rest_s", float("nan"))])
def test_bad_adaptation_options_are_refused_by_name(field, value):
    with pytest.raises(InvalidInputError, match=field):
        AdaptOptions(**{field: value})


@pytest.mark.slow
def test_hair_estimate_adapt_marks_each_change_and_saves_the_adapted_preset(tmp_path, session):
    folder = session[0]
    table, preset = tmp_path / "e.csv", tmp_path / "adapted.toml"
    done = subprocess.run([sys.executable, "-m", "hair.cli", "estimate", str(folder / "trace.csv"), "--goals",
                           str(folder / "goals.json"), "--adapt", "--param", "commit=0.99", "--param",
                           "commit_no_gaze=0.99", "-o", str(table), "--adapt-save", str(preset)],
                          capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    assert "40 completed reaches" in done.stdout and "change(s) of parameters" in done.stdout
    with open(table, newline="") as fh:
        versions = [int(r["params"]) for r in csv.DictReader(fh)]
    assert versions[0] == 0 and versions == sorted(versions)
    params = tomllib.loads(preset.read_text())["params"]
    assert set(params) >= {"commit", "commit_no_gaze"}


def test_in_the_background_the_same_change_comes_at_a_later_rest(session):
    """A live session tunes in a worker thread: the sample path never waits for it, and the change it
    finds is the one a replay finds, taken at a rest after the tuning finished."""
    _, obs, goals, _ = session
    replay = AdaptiveEstimator(goals, "hair", CRIPPLED, options=OPTIONS)
    replay.run(obs)
    live = AdaptiveEstimator(goals, "hair", CRIPPLED, options=OPTIONS, background=True)
    for o in obs:
        live.update(o)
        if live.changes:
            break
        if live._worker is not None:  # the test waits; a live session goes on with its samples
            live.wait()
    assert live.changes and live.changes[0].params == replay.changes[0].params
    assert live.changes[0].t > replay.changes[0].t


def test_a_live_session_answers_through_an_adapting_estimator_and_hair_live_refuses_two_hands():
    from helpers import HEADSET_GOALS, headset_frames

    from hair.cli import build_parser
    from hair.cli.live import _adapting
    from hair.live import LiveSession

    adaptive = AdaptiveEstimator(HEADSET_GOALS, "hair", options=OPTIONS, background=True)
    session = LiveSession(HEADSET_GOALS, frame="openxr", estimator=adaptive)
    answers = [session.handle(f) for f in headset_frames(np.array([0.5, 0.0, 0.85]))]
    assert all("error" not in a for a in answers) and len(adaptive.observations) == len(answers)
    args = build_parser().parse_args(["live", "--goals", "g.json", "--adapt"])
    with pytest.raises(InvalidInputError, match="--adapt follows the right hand alone"):
        _adapting(args, HEADSET_GOALS, {}, ("right", "left"))
    assert isinstance(_adapting(args, HEADSET_GOALS, {}, ("right",)), AdaptiveEstimator)
