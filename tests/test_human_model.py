"""The measured human model reproduces what was measured on real people (docs/human_model.json)."""

import json
from pathlib import Path

import numpy as np
import pytest

from hair.bench.motion_stats import summarise_stats
from hair.bench.reaches import make_suite
from hair.errors import UnknownNameError
from hair.human.model import IDEAL, MEASURED, resolve_human

MEASURED_JSON = Path(__file__).resolve().parents[1] / "docs" / "human_model.json"

# statistic: (quantiles compared, tolerance); values from the Vicon reaches, the suite's noise-free
# reaches without a scripted pause (the tracker noise and the pause are conditions of the suite, not of
# the person).
TOLERANCES = {
    "rest_offset_m": (("q25", "q50", "q75"), 0.01),
    "rest_drop_m": (("q25", "q50", "q75"), 0.01),
    "duration_s": (("q25", "q50", "q75"), 0.3),
    "peak_ratio": (("q25", "q50", "q75"), 0.2),
    "head_arrival_deg": (("q25", "q50", "q75"), 4.0),
    "head_lead_s": (("q25", "q50", "q75"), 0.25),
    "head_turned_share": (("value",), 0.07),
    "submovement_share": (("value",), 0.07),
}


@pytest.fixture(scope="module")
def suite_stats():
    reaches = [r for r in make_suite(2400, 0) if r.condition.gaze and r.condition.noise == 0 and not r.condition.pause]
    return summarise_stats(reaches)


@pytest.mark.slow
@pytest.mark.parametrize("stat", sorted(TOLERANCES))
def test_measured_model_matches_the_recordings(suite_stats, stat):
    real = json.loads(MEASURED_JSON.read_text())["statistics"]
    keys, tol = TOLERANCES[stat]
    for key in keys:
        assert suite_stats[stat][key] == pytest.approx(real[stat][key], abs=tol), (stat, key)


@pytest.mark.slow
def test_ideal_model_ends_on_the_goal_and_measured_off_it():
    for human, low, high in ((IDEAL, 0.0, 1e-9), (MEASURED, 0.02, 0.08)):
        reaches = [r for r in make_suite(200, 1, human=human) if r.condition.noise == 0]
        stats = summarise_stats(reaches)
        assert low <= stats["rest_offset_m"]["q50"] <= high, human.name


@pytest.mark.slow
def test_measured_reach_is_scored_to_the_arrival_and_loses_the_hand_sometimes():
    reaches = make_suite(400, 2)
    assert all(r.end is not None and r.end < len(r.observations) for r in reaches)
    lost = [any(o.hand is None for o in r.observations) for r in reaches]
    assert 0.03 < np.mean(lost) < 0.2  # loss_share 0.1


def test_suite_is_deterministic_for_a_seed_and_names_are_checked():
    a, b = make_suite(30, 4), make_suite(30, 4)
    assert all(np.array_equal(x.observations[-1].hand, y.observations[-1].hand) for x, y in zip(a, b))
    assert resolve_human("ideal") is IDEAL
    with pytest.raises(UnknownNameError, match="unknown human model 'robot'"):
        make_suite(5, 0, human="robot")
