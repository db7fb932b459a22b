"""The fair reach: scored from its onset, so naming the goal the hand still rests on is no wrong commit."""

from dataclasses import dataclass

import numpy as np

from hair.bench.onset import ONSET_ZONE_M as ZONE_M
from hair.bench.onset import onset_index
from hair.bench.quality import Entry, evaluate, summarise
from hair.bench.reaches import Reach
from hair.bench.sessions import SessionCondition
from hair.types import Goal, Observation

GOALS = (Goal("a", [0.4, 0.0, 0.8]), Goal("b", [0.4, -0.4, 0.8]))


def _goal_to_goal(rate: float = 30.0) -> Reach:
    """The hand rests on a for 0.5 s, then reaches b in 1 s; the label starts 0.2 s before it sets off."""
    t = np.arange(0.0, 1.8, 1.0 / rate)
    s = np.clip((t - 0.5) / 1.0, 0.0, 1.0)
    s = s ** 3 * (10 - 15 * s + 6 * s * s)
    a, b = np.array(GOALS[0].position), np.array(GOALS[1].position)
    obs = tuple(Observation(float(x), a + (b - a) * y) for x, y in zip(t, s))
    start = int(np.searchsorted(t, 0.3))
    return Reach(SessionCondition("s", False, "test"), GOALS, "b", obs, start)


@dataclass(frozen=True)
class _Fixed(Entry):
    """An estimator that names the goal nearest the hand once it is in its zone (else unknown)."""

    def timeline(self, goals, observations, thresholds=()):
        pts = np.array([g.position for g in goals])
        out = []
        for o in observations:
            d = np.linalg.norm(pts - o.hand, axis=1)
            out.append(goals[int(d.argmin())].id if d.min() < ZONE_M else "unknown")
        return {None: out}


def test_the_onset_is_where_the_hand_leaves_the_departure_goals_zone():
    reach = _goal_to_goal()
    k = onset_index(reach)
    hand = [o.hand for o in reach.observations]
    assert k > reach.start
    assert np.linalg.norm(hand[k] - GOALS[0].position) >= ZONE_M > np.linalg.norm(hand[k - 1] - GOALS[0].position)


def test_naming_the_departure_goal_before_the_onset_is_no_wrong_commit():
    reach = _goal_to_goal()
    rows = evaluate([reach], [_Fixed("fixed")])
    assert not rows[0]["wrong_commit"] and rows[0]["final_correct"]
    assert rows[0]["wrong_commit_labelled"]  # the labelled start counted it: the change is reported
    summary = summarise(rows)[0]
    assert summary["wrong_commits"] == 0.0 and summary["wrong_commits_labelled"] == 1.0


def test_a_reach_that_sets_off_away_from_goals_begins_when_the_hand_moves():
    a = np.array([0.2, -0.2, 0.95])
    t = np.arange(0.0, 1.5, 1 / 30)
    s = np.clip((t - 0.5) / 0.8, 0, 1)
    obs = tuple(Observation(float(x), a + (np.array(GOALS[0].position) - a) * y) for x, y in zip(t, s))
    reach = Reach(SessionCondition("s", False, "test"), GOALS, "a", obs, 3)
    k = onset_index(reach)
    assert 0.5 < obs[k].t < 0.7  # the first samples moving faster than 0.15 m/s


def test_an_estimator_that_cannot_take_the_goal_count_is_skipped_with_its_reason(capsys):
    """The paper's beta and gamma allow at most 19 goals; a comparison over 31 leaves it out, not the run."""
    goals = tuple(Goal(f"g{k}", [0.3 + 0.02 * k, 0.0, 0.8]) for k in range(31))
    reach = _goal_to_goal()._replace(goals=goals, truth="g0")
    rows = evaluate([reach], [Entry("paper", preset="paper"), Entry("nearest_goal", peer="nearest_goal")])
    assert {r["estimator"] for r in rows} == {"nearest_goal"}
    assert "skipping paper: beta=0.05 and gamma=0.05 make the transition matrix non-stochastic for 31 goals" \
        in capsys.readouterr().err
