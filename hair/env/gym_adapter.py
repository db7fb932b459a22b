"""A Gymnasium adapter over the dm_env environment: the many libraries that speak Gym train on it."""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium
import numpy as np
from dm_env import specs

from hair.env.task import WorkcellEnvironment

__all__ = ["GymEnv", "space"]


def space(spec) -> gymnasium.Space:
    """The Gymnasium space of a dm_env spec (dicts of them become a Dict space)."""
    if isinstance(spec, dict):
        return gymnasium.spaces.Dict({k: space(v) for k, v in spec.items()})
    if isinstance(spec, specs.DiscreteArray):
        return gymnasium.spaces.Discrete(spec.num_values)
    if isinstance(spec, specs.BoundedArray):
        low = np.broadcast_to(spec.minimum, spec.shape).astype(spec.dtype)
        high = np.broadcast_to(spec.maximum, spec.shape).astype(spec.dtype)
        return gymnasium.spaces.Box(low, high, spec.shape, spec.dtype)
    return gymnasium.spaces.Box(-np.inf, np.inf, spec.shape, spec.dtype)


class GymEnv(gymnasium.Env):
    """``reset`` and ``step`` of a :class:`WorkcellEnvironment` as Gymnasium's; an episode ends
    (``terminated``) with the scenario's script. ``info`` carries the control step's events and, at the
    end, the episode's summary."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": []}

    def __init__(self, env: WorkcellEnvironment) -> None:
        self.env = env
        self.observation_space = space(env.observation_spec())
        self.action_space = space(env.action_spec())

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self.env.task.reseed(seed)
        timestep = self.env.reset()
        return timestep.observation, {}

    def step(self, action):
        timestep = self.env.step(action)
        info: dict[str, Any] = {"events": [tuple(e) for e in self.env.task.events]}
        if timestep.last():
            info["summary"] = self.env.task.summary()
        return timestep.observation, float(timestep.reward), timestep.last(), False, info
