"""hair.env: the workcell as a dm_env environment (dm_control rl.control) and a Gymnasium one."""

import json
import unittest

import numpy as np
import pytest
from dm_env import test_utils
from gymnasium.utils.env_checker import check_env
from rerun.chunk import RrdReader

import hair.env
from hair.env.policies import AvoidPolicy, RandomPolicy, make_policy
from hair.errors import InvalidInputError, UnknownNameError
from hair.record.plot import read_probabilities
from hair.runner import run_scenario
from hair.scenario import load_scenario

SHORT = "ssm_lunge"  # 493 samples, four goals, the safety layer in mode stop


def _episode(env, policy):
    """Run one episode; its rewards, observations and the summary."""
    ts = env.reset()
    rewards, observations = [], [ts.observation]
    while not ts.last():
        ts = env.step(policy(ts.observation))
        rewards.append(ts.reward)
        observations.append(ts.observation)
    return rewards, observations, env.task.summary()


@pytest.mark.slow
class DmEnvConformance(test_utils.EnvironmentTestMixin, unittest.TestCase):
    """dm_env's own conformance checks, over whole episodes (so the end-of-episode contract is tested)."""

    def make_object_under_test(self):
        return hair.env.load(SHORT, seed=0)

    def make_action_sequence(self):
        rng = np.random.default_rng(0)
        n = self.environment.task.loop.n
        for _ in range(n + 3):
            yield int(rng.integers(self.environment.action_spec().num_values))


@pytest.mark.slow
class DmEnvJointVelocityConformance(DmEnvConformance):
    def make_object_under_test(self):
        return hair.env.load(SHORT, seed=0, action="joint_velocity")

    def make_action_sequence(self):
        rng = np.random.default_rng(0)
        spec = self.environment.action_spec()
        for _ in range(self.environment.task.loop.n + 3):
            yield rng.uniform(spec.minimum, spec.maximum) * 0.5


@pytest.mark.slow
def test_gymnasium_accepts_the_adapter():
    env = hair.env.gym(SHORT, seed=0)
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=2)
    assert env.observation_space.contains(obs)
    assert env.action_space.n == len(env.env.task.goal_names) + 2


@pytest.mark.slow
def test_the_auto_policy_is_hair_run_of_the_same_scenario_and_seed(tmp_path):
    for name, seed in (("yield_random", 1), ("ssm_shared_goal", 0)):  # each reaches goals
        env = hair.env.load(name, seed=seed)
        rewards, _obs, summary = _episode(env, make_policy("yield", env))
        run = run_scenario(load_scenario(name), seed=seed, record=False).summary
        assert summary["robot"]["goals_chosen"] == run["robot"]["goals_chosen"]
        assert summary["robot"]["conflicts"] == run["robot"]["conflicts"]
        assert summary["robot"]["events"] == run["robot"]["events"]
        assert summary["safety"]["contacts"] == run["safety"]["contacts"]
        assert summary["safety"]["violations"] == run["safety"]["violations"]
        assert summary["states"] == run["states"]
        reached = run["safety"]["goals_reached"]
        assert reached > 0
        assert sum(r > 0.5 for r in rewards) == reached  # one reward per goal reached


@pytest.mark.slow
def test_the_same_seed_and_actions_give_the_same_episode_and_another_seed_another():
    def run(seed):
        env = hair.env.load(SHORT, seed=seed)
        return _episode(env, RandomPolicy(env, seed=5))

    a, b, c = run(3), run(3), run(4)
    assert a[0] == b[0]
    for oa, ob in zip(a[1], b[1]):
        for key in oa:
            np.testing.assert_array_equal(oa[key], ob[key])
    assert any(not np.array_equal(x["hand_pos"], y["hand_pos"]) for x, y in zip(a[1], c[1]))
    env = hair.env.load(SHORT, seed=3)  # episode 2 of one environment uses seed + 1
    _episode(env, RandomPolicy(env, seed=5))
    second = _episode(env, RandomPolicy(env, seed=5))
    np.testing.assert_array_equal(second[1][-1]["hand_pos"], c[1][-1]["hand_pos"])


def test_observations_say_what_the_cell_and_the_estimator_say():
    env = hair.env.load(SHORT, seed=0)
    ts = env.reset()
    spec = env.observation_spec()
    assert set(ts.observation) == set(spec)
    task = env.task
    for _ in range(150):
        ts = env.step(len(task.goal_names) + 1)
    obs, loop = ts.observation, task.loop
    np.testing.assert_allclose(obs["estimate"], loop.estimates[-1].probs)
    assert obs["estimate"].sum() == pytest.approx(1.0)
    np.testing.assert_allclose(obs["arm_qpos"], loop.cell.arm_state()[0])
    np.testing.assert_allclose(obs["tool_pos"], loop.cell.tool_position())
    np.testing.assert_allclose(obs["hmd_pos"], loop.sensed.sample.head)
    assert obs["hand_actions"].sum(axis=1).tolist() == [1.0] * len(task.hands)
    assert obs["time"][0] == pytest.approx(150 / 60.0)
    assert -10 <= obs["safety_margin"][0] <= 10


def test_goal_actions_move_the_arm_and_hold_keeps_it():
    env = hair.env.load(SHORT, seed=0, safety="off")
    task = env.task
    env.reset()
    target = 2
    for _ in range(240):  # 4 s: go to goal 2, then hold
        ts = env.step(target if ts_first(task) else len(task.goal_names))
    hover = task.loop.coworker.hover[task.goal_names[target]]
    assert np.linalg.norm(ts.observation["tool_pos"] - hover) < 0.02
    assert [e.kind for e in task.loop.coworker.supervisor.events[:2]] == ["chosen", "reached"]


def ts_first(task) -> bool:
    return task.loop.k == 1


@pytest.mark.slow
def test_joint_velocities_move_the_arm_and_the_safety_layer_still_stops_it():
    env = hair.env.load(SHORT, seed=0, action="joint_velocity", safety="off")
    env.reset()
    q0 = env.task.loop.cell.arm_state()[0].copy()
    v = np.zeros(6)
    v[0] = 0.3
    for _ in range(60):
        ts = env.step(v)
    assert ts.observation["arm_qpos"][0] - q0[0] == pytest.approx(0.3 * 1.0, abs=0.05)
    guarded = hair.env.load(SHORT, seed=0, action="joint_velocity", safety="stop")
    _rewards, _obs, summary = _episode(guarded, lambda obs: np.full(6, 0.5))
    assert summary["safety"]["protective_stops"] >= 1
    assert summary["safety"]["contacts"] == 0


@pytest.mark.parametrize("action, words", [
    (9, "integer in 0..5"), (-1, "integer in 0..5"), (1.5, "integer in 0..5"), ([1, 2], "one integer"),
    ("x", "one integer"), (np.nan, "integer in 0..5"),
])
def test_a_bad_goal_action_is_a_clear_error(action, words):
    env = hair.env.load(SHORT)
    env.reset()
    with pytest.raises(InvalidInputError, match=words):
        env.step(action)


@pytest.mark.parametrize("action, words", [
    (np.zeros(5), r"shape \(6,\)"), (np.full(6, np.nan), "finite"), (np.full(6, 9.0), "exceeds the limits"),
])
def test_a_bad_joint_velocity_is_a_clear_error(action, words):
    env = hair.env.load(SHORT, action="joint_velocity")
    env.reset()
    with pytest.raises(InvalidInputError, match=words):
        env.step(action)


def test_bad_settings_are_refused():
    with pytest.raises(InvalidInputError, match="has no arm"):
        hair.env.load("paper_test1")
    with pytest.raises(InvalidInputError, match="action must be one of"):
        hair.env.load(SHORT, action="torque")
    with pytest.raises(UnknownNameError):
        make_policy("greedy", hair.env.load(SHORT))
    with pytest.raises(InvalidInputError, match="reward conflict"):
        hair.env.RewardConfig(conflict=-1.0)


@pytest.mark.slow
def test_an_episode_is_recorded_like_a_run(tmp_path):
    env = hair.env.load(SHORT, seed=0, record=tmp_path / "episode.rrd")
    _r, observations, _s = _episode(env, AvoidPolicy(env))
    _episode(env, AvoidPolicy(env))
    paths = env.task.recorder.paths
    assert [p.name for p in paths] == ["episode.rrd", "episode_1.rrd"]
    series = read_probabilities(paths[0])  # what hair plot reads from a run's recording
    goal = env.task.estimate_labels[0]
    np.testing.assert_allclose(series[goal].values, [o["estimate"][0] for o in observations[:-1]])
    entities = {chunk.entity_path for chunk in RrdReader(str(paths[0])).store().stream()}
    assert "/robot/events" in entities and any(e.startswith("/world") for e in entities)


@pytest.mark.slow
def test_the_summary_is_the_runs_summary():
    env = hair.env.load(SHORT, seed=0)
    _r, _o, summary = _episode(env, make_policy("yield", env))
    json.dumps(summary)
    assert summary["samples"] == env.task.loop.n and summary["status"] == "ok"
