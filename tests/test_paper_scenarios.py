"""Regression tests of the paper preset on the paper's experiments, written from the paper's text
(Puljiz et al. 2021, "Experiments"): the estimate standing through a tracking loss, the effect of alpha
and beta, the same states on detected goals."""

import dataclasses

import numpy as np
import pytest

from hair.estimation.metrics import Segment, remove_blips
from hair.runner import run_scenario
from hair.scenario import load_scenario
from hair.sim.sensors import SensorConfig

BLIP_S = 0.2
NAMES = ("paper_test1", "paper_test2", "paper_test3")


def _run(name, preset="paper", **params):
    return run_scenario(load_scenario(name), seed=0, preset=preset, params=params)


def _states(summary):
    return [s.state for s in remove_blips([Segment(*row) for row in summary["states"]], BLIP_S)]


# What each paper scenario must do (the goals in order, unknown between them for the paper preset, hair's
# own sequence, irrational while paper_test3 faces away, the sphere at the end, no wrong commit) is the
# scenarios' own expectations (Expect), checked by tests/test_expectations.py and pytest --hair. What stays
# here is what a single run's expectations cannot state: probabilities frozen while the hand is lost, the
# paper's parameter studies across runs, and the same states on the goals the HMD detected.


def test_tracking_loss_leaves_the_estimate_standing_while_the_hand_is_lost():
    result = _run("tracking_loss")
    lost = [(e, o) for e, o in zip(result.estimates, result.observations) if o.hand is None]
    assert len(lost) == pytest.approx(0.5 * 60, abs=1)
    first = lost[0][0]
    assert all(not e.updated and e.state == first.state and np.array_equal(e.probs, first.probs) for e, _ in lost)
    assert result.summary["reaches"][0]["final_estimate"] == "cube"


def _noisy(name, noise=0.001):
    """The paper's parameter sweeps show jitter in real hand tracking: sweep on 1 mm keypoint noise."""
    return dataclasses.replace(load_scenario(name), sensors=SensorConfig(hand_noise_m=noise))


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_time_in_unknown_and_goal_switches_grow_with_alpha(name):
    sc = _noisy(name)
    sums = [run_scenario(sc, seed=0, preset="paper", params={"alpha": a}).summary for a in (0.05, 0.3, 0.6)]
    unknown = [s["time_in_state_s"].get("unknown", 0.0) for s in sums]
    switches = [s["leading_goal_switches"] for s in sums]
    assert unknown[0] < unknown[1] < unknown[2]
    assert switches[0] < switches[1] < switches[2]


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_time_in_unknown_shrinks_as_beta_grows(name):
    sc = _noisy(name)
    unknown = [run_scenario(sc, seed=0, preset="paper", params={"beta": b}).summary["time_in_state_s"].get("unknown", 0.0)
               for b in (0.01, 0.05, 0.2)]
    assert unknown[0] > unknown[1] > unknown[2]


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_the_hair_preset_gives_the_same_states_on_the_goals_the_hmd_detected(name):
    """Run on the surveyed cell (goals detected from the HMD's RGB-D, a few millimetres off), the hair
    preset gives the same state sequence as on the true goal points. (The paper preset does not: with
    the hand resting a few millimetres from a detected goal point, its direction test reads the hand's
    small motions as leaving the goal; docs/perception.md.)"""
    from hair.sim.survey import SurveyConfig

    true = _run(name, preset="hair")
    detected = run_scenario(load_scenario(name), seed=0, preset="hair", survey=SurveyConfig())
    assert 0.0 < detected.summary["survey"]["max_goal_error_m"] < 0.01
    assert _states(detected.summary) == _states(true.summary)
    assert all(r["final_estimate"] == r["goal"] for r in detected.summary["reaches"])
