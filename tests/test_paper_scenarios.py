"""Regression tests of the paper preset on the paper's experiments, written from the paper's text
(Puljiz et al. 2021, "Experiments"): unknown between goals, goals in the scripted order, irrational
when facing away, the effect of alpha and beta."""

import dataclasses
import math

import numpy as np
import pytest

from hair.estimation.metrics import Segment, remove_blips
from hair.runner import run_scenario
from hair.scenario import load_scenario
from hair.sim.layout import load_layout
from hair.sim.sensors import SensorConfig

BLIP_S = 0.2
ORDER = {
    "paper_test1": ["cylinder", "cube", "sphere"],
    "paper_test2": ["cube", "cylinder", "cube", "sphere"],
    "paper_test3": ["sphere", "cube", "cylinder"],
}


def _run(name, preset="paper", **params):
    return run_scenario(load_scenario(name), seed=0, preset=preset, params=params)


def _states(summary, until=math.inf):
    segs = [Segment(*row) for row in summary["states"] if row[0] < until]
    return [s.state for s in remove_blips(segs, BLIP_S)]


def _expected(goals):
    out = ["unknown"]
    for k, goal in enumerate(goals):
        out += ([] if k == 0 else ["unknown"]) + [goal]
    return out


@pytest.fixture(scope="module")
def runs():
    return {name: _run(name) for name in ORDER}


# The goals in the scripted order with unknown between them (paper_test1, paper_test2, paper preset) are
# the scenarios' own expectations (Expect.states), checked by tests/test_expectations.py and pytest --hair.


def test_paper_test3_is_irrational_while_facing_away_and_returns_to_the_sphere(runs):
    result = runs["paper_test3"]
    s = result.summary
    # Before the worker withdraws the hand and turns (the first long spell heading for no goal):
    withdraw = next(t0 for t0, t1, g in s["ground_truth"] if g is None and t0 > 1.0 and t1 - t0 > 0.5)
    assert _states(s, until=withdraw) == _expected(ORDER["paper_test3"])
    # Facing away: the body has turned more than 125 degrees from the goals, which lie behind the gaze.
    motion = load_scenario("paper_test3").motion(load_layout("paper_arc"))
    away = [e for e in result.estimates if abs(math.remainder(motion.state(e.t).body_yaw, 2 * math.pi)) > 2.2]
    assert away, "the script never faces away"
    assert sum(e.state == "irrational" for e in away) > 0.5 * len(away)
    assert s["reaches"][-1]["goal"] == "sphere" and s["reaches"][-1]["final_estimate"] == "sphere"
    assert result.estimates[-1].state == "sphere"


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


@pytest.mark.parametrize("name", list(ORDER))
def test_time_in_unknown_and_goal_switches_grow_with_alpha(name):
    sc = _noisy(name)
    sums = [run_scenario(sc, seed=0, preset="paper", params={"alpha": a}).summary for a in (0.05, 0.3, 0.6)]
    unknown = [s["time_in_state_s"].get("unknown", 0.0) for s in sums]
    switches = [s["leading_goal_switches"] for s in sums]
    assert unknown[0] < unknown[1] < unknown[2]
    assert switches[0] < switches[1] < switches[2]


@pytest.mark.parametrize("name", list(ORDER))
def test_time_in_unknown_shrinks_as_beta_grows(name):
    sc = _noisy(name)
    unknown = [run_scenario(sc, seed=0, preset="paper", params={"beta": b}).summary["time_in_state_s"].get("unknown", 0.0)
               for b in (0.01, 0.05, 0.2)]
    assert unknown[0] > unknown[1] > unknown[2]


@pytest.mark.parametrize("name", list(ORDER))
def test_the_hair_preset_keeps_the_papers_goals_unknown_between_them_irrational_and_return(name):
    """The ``hair`` preset keeps: unknown at the start, the goals in the scripted order, every reach
    ending on its goal, irrational while facing away, the return to the sphere.

    Changed with the real-people retune (docs/real_motion.md): the preset no longer passes through
    unknown between two goals. A head that points more than 10 degrees from every goal is now read as
    no gaze (``gaze_off_goals``), because real heads point 15-36 degrees from the goal the hand comes to
    rest at and their gaze evidence vetoed the hand's (real held-out reaches with the head: 0.000 final
    accuracy before, 0.544 after). So while the simulated head sweeps between goals, the hand, still
    resting on the last goal, holds it, until the gaze lands on the next. Any unknown spell between goals
    that remains is short (under 0.3 s)."""
    result = _run(name, preset="hair")
    s = result.summary
    withdraw = next((t0 for t0, t1, g in s["ground_truth"] if g is None and t0 > 1.0 and t1 - t0 > 0.5), math.inf)
    segs = [Segment(*row) for row in s["states"] if row[0] < withdraw]
    states = [x.state for x in remove_blips(segs, 0.05)]
    assert states[0] == "unknown"
    assert [g for g in states[1:] if g != "unknown"] == [g for g in _expected(ORDER[name]) if g != "unknown"]
    between = [x.t_end - x.t_start for x in segs[1:] if x.state == "unknown"]
    assert all(d < 0.3 for d in between)
    assert all(r["final_estimate"] == r["goal"] for r in s["reaches"])
    assert s["metrics"]["wrong_commits"] == 0.0
    if name == "paper_test3":
        motion = load_scenario(name).motion(load_layout("paper_arc"))
        away = [e for e in result.estimates if abs(math.remainder(motion.state(e.t).body_yaw, 2 * math.pi)) > 2.2]
        # It reaches irrational while facing away, in shorter spells than the paper's (gaze-only updates
        # see the side goals at 60-90 degrees and hold the rationality indicator near its threshold).
        assert sum(e.state == "irrational" for e in away) >= 0.1 * len(away)
        assert result.estimates[-1].state == "sphere"


@pytest.mark.parametrize("name", list(ORDER))
def test_the_hair_preset_gives_the_same_states_on_the_goals_the_hmd_detected(name):
    """Run on the surveyed cell (goals detected from the HMD's RGB-D, a few millimetres off), the hair
    preset gives the same state sequence as on the true goal points. (The paper preset does not: with
    the hand resting a few millimetres from a detected goal point, its direction test reads the hand's
    small motions as leaving the goal; docs/perception.md.)"""
    from hair.survey import SurveyConfig

    true = _run(name, preset="hair")
    detected = run_scenario(load_scenario(name), seed=0, preset="hair", survey=SurveyConfig())
    assert 0.0 < detected.summary["survey"]["max_goal_error_m"] < 0.01
    assert _states(detected.summary) == _states(true.summary)
    assert all(r["final_estimate"] == r["goal"] for r in detected.summary["reaches"])
