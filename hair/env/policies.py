"""Policies over the ``goal`` action, the numbers a learned policy has to beat: the hand-written
behaviours, a random one and a simple intention-aware one.

A policy is called with a dm_env TimeStep's observation and returns an action. The hand-written
behaviours (``yield``, ``assist``, ``ignore``) act through ``auto``: the environment's supervisor runs the
behaviour (load the environment with ``behaviour=``), so the policy's episode is the run ``hair run``
makes of the same scenario and seed.
"""

from __future__ import annotations

import numpy as np

from hair.errors import UnknownNameError
from hair.robot.supervisor import BEHAVIOURS

__all__ = ["POLICIES", "AvoidPolicy", "BehaviourPolicy", "RandomPolicy", "make_policy"]

AT_REST_RAD_S = 0.02


class BehaviourPolicy:
    """The scenario's behaviour (``auto`` every step); ``behaviour`` names it for the environment."""

    def __init__(self, env, behaviour: str) -> None:
        self.behaviour = behaviour
        self.auto = int(env.action_spec().num_values) - 1

    def __call__(self, observation) -> int:
        return self.auto


class RandomPolicy:
    """Whenever the arm is at rest, a goal drawn at random (seeded); otherwise hold."""

    def __init__(self, env, seed: int = 0) -> None:
        self.goals = int(env.action_spec().num_values) - 2
        self.rng = np.random.default_rng(seed)

    def __call__(self, observation) -> int:
        if np.abs(observation["arm_qvel"]).max() < AT_REST_RAD_S:
            return int(self.rng.integers(self.goals))
        return self.goals  # hold


class AvoidPolicy:
    """Intention-aware and simple: whenever the arm is at rest, or the worker's estimated goal is the one
    the arm heads for, go to the goal the worker is least likely to want (and not the one the arm is at)."""

    def __init__(self, env) -> None:
        task = env.task
        self.goal_names = task.goal_names
        labels = task.estimate_labels
        self.index = [labels.index(g) if g in labels else None for g in self.goal_names]
        self.current: int | None = None

    def __call__(self, observation) -> int:
        p = observation["estimate"]
        g = len(self.goal_names)
        wants = [0.0 if k is None else float(p[k]) for k in self.index]
        at_rest = np.abs(observation["arm_qvel"]).max() < AT_REST_RAD_S
        if self.current is not None and not at_rest and wants[self.current] < 0.5:
            return g  # hold: carry on
        options = [k for k in range(g) if k != self.current] or list(range(g))
        self.current = min(options, key=lambda k: (wants[k], k))
        return self.current


POLICIES = (*BEHAVIOURS, "random", "avoid")
"""The policies ``tools/bench_env.py`` scores."""


def make_policy(name: str, env, seed: int = 0):
    """The policy ``name`` (one of :data:`POLICIES`) for ``env``."""
    if name in BEHAVIOURS:
        return BehaviourPolicy(env, name)
    if name == "random":
        return RandomPolicy(env, seed)
    if name == "avoid":
        return AvoidPolicy(env)
    raise UnknownNameError(f"unknown policy {name!r}; policies: {list(POLICIES)}")
