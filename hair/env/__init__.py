"""The workcell as a learning environment: dm_env (dm_control's ``rl.control``) and a Gymnasium adapter,
with the worker's intention estimate in the observation.

    env = hair.env.load("yield_random", seed=0)            # a dm_env.Environment
    timestep = env.reset()
    while not timestep.last():
        timestep = env.step(policy(timestep.observation))
    env.task.summary()                                      # the episode's summary, as hair run writes it

``hair.env`` imports the simulator; nothing below it imports ``hair.env`` (docs/env.md).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hair.env.task import ACTION_KINDS, HairTask, RewardConfig, WorkcellEnvironment, WorkcellPhysics
from hair.loop import LoopOptions
from hair.scenario import Scenario, load_scenario

__all__ = ["ACTION_KINDS", "HairTask", "RewardConfig", "gym", "load"]


def load(scenario: str | Scenario, seed: int = 0, human: str | None = None, safety: str | None = None,
         action: str = "goal", preset: str = "hair", params: dict[str, Any] | None = None,
         reward: RewardConfig | None = None, behaviour: str | None = None,
         record: str | Path | None = None) -> WorkcellEnvironment:
    """The scenario (a name or a :class:`Scenario` with an arm) as a dm_env environment.

    Args:
        scenario: The cell, the worker's script and the arm.
        seed: The first episode's seed (episode i: seed + i); the same seed and actions give the same episode.
        human: ``ideal`` or ``measured`` (None: the scenario's worker).
        safety: The safety layer's mode, ``off``, ``stop`` or ``scale`` (None: the scenario's).
        action: ``goal`` (discrete: the arm's goals by index, then ``hold``, then ``auto``: the scenario's
            behaviour decides this step) or ``joint_velocity`` (bounded by the arm's velocity limits,
            slowed or stopped by the safety layer).
        preset, params: The estimator.
        reward: The reward's weights (:class:`RewardConfig`).
        behaviour: The arm's behaviour for ``auto`` (``yield``, ``assist``, ``ignore``; None: the scenario's).
        record: Record every episode to Rerun: episode 0 into this ``.rrd`` file, episode i into STEM_i.rrd.
    """
    import dataclasses

    from hair.env.recording import EpisodeRecorder

    scen = load_scenario(scenario) if isinstance(scenario, str) else scenario
    if behaviour is not None and scen.robot is not None:
        scen = dataclasses.replace(scen, robot=dataclasses.replace(scen.robot, behaviour=behaviour))
    task = HairTask(scen, LoopOptions(seed, preset, dict(params or {}), human, safety), action,
                    reward or RewardConfig(), None if record is None else EpisodeRecorder(record))
    physics = WorkcellPhysics.of(task.loop)
    return WorkcellEnvironment(physics, task, time_limit=float("inf"))


def gym(scenario: str | Scenario, **kwargs: Any):
    """:func:`load`'s environment behind the Gymnasium API (spaces from the dm_env specs)."""
    from hair.env.gym_adapter import GymEnv

    return GymEnv(load(scenario, **kwargs))
