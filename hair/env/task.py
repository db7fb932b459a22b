"""The workcell as a dm_control ``rl.control`` task: one control step per HMD sample, the physics between
at its own rate (1 kHz), the worker's intention estimate in the observation.

The task owns a :class:`hair.loop.ClosedLoop` per episode, the same loop ``hair run`` runs, so a policy
that lets the scenario's behaviour act (``auto``) produces the run ``hair run`` produces. A control step
applies the action at the current sample (:meth:`ClosedLoop.decide`), steps the physics to the next sample
(:meth:`WorkcellPhysics.step`) and senses it. An episode has one step per HMD sample of the scenario's
script; the last step's observation is of the last sample.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from dm_control import mujoco
from dm_control.mujoco import wrapper
from dm_control.rl import control
from dm_env import specs

from hair.errors import InvalidInputError
from hair.loop import ClosedLoop, Command, LoopOptions
from hair.scenario import Scenario
from hair.types import ACTIONS, UNKNOWN, check_number

__all__ = ["ACTION_KINDS", "HairTask", "RewardConfig", "WorkcellEnvironment", "WorkcellPhysics"]

ACTION_KINDS = ("goal", "joint_velocity")
HAND_LABELS = (*ACTIONS, UNKNOWN)
MARGIN_CLIP_M = 10.0
"""The safety margin in the observation is clipped to +-this [m] (it is infinite with nobody near)."""


@dataclass(frozen=True)
class RewardConfig:
    """The reward of one control step: ``reached`` per goal the arm reached in it, minus ``conflict`` per
    new conflict (a hand and the tool at the same goal), minus ``contact_per_s`` per second of MuJoCo
    contact between the worker's hands or forearms and the arm, minus ``violation_per_s`` per second in
    which the true separation margin (ISO/TS 15066) was negative while the arm moved outside a protective
    stop (in the paper's small cell with the layer off that is most of the time). With ``joint_velocity``
    actions a goal counts as reached when the tool comes within ``reach_m`` of its hover point."""

    reached: float = 1.0
    conflict: float = 1.0
    contact_per_s: float = 10.0
    violation_per_s: float = 1.0
    reach_m: float = 0.05

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            check_number(getattr(self, f.name), f"reward {f.name}", 0.0)


class WorkcellPhysics(mujoco.Physics):
    """dm_control's Physics over the workcell's own MuJoCo data; one :meth:`step` is one HMD period,
    the arm's servos following their schedule at every 1 ms substep in between (:meth:`ClosedLoop.advance`)."""

    loop: ClosedLoop | None = None

    @classmethod
    def of(cls, loop: ClosedLoop) -> WorkcellPhysics:
        physics = cls(wrapper.MjData(loop.cell.data))
        physics.loop = loop
        return physics

    def attach(self, loop: ClosedLoop) -> None:
        """Take over a new episode's loop (and its MuJoCo data)."""
        self.loop = loop
        self._reload_from_data(wrapper.MjData(loop.cell.data))

    def step(self, nstep: int = 1) -> None:
        if self.loop is not None and not self.loop.done:
            self.loop.advance()

    def reset(self, keyframe_id=None) -> None:
        """Nothing: an episode starts from a freshly built loop (:meth:`HairTask.initialize_episode`), whose
        state MuJoCo's reset would wipe (the arm at home, the worker posed at the first sample)."""


class WorkcellEnvironment(control.Environment):
    """``rl.control.Environment`` whose control step is one HMD sample (not a whole number of 1 ms physics
    steps: 60 Hz is 16.67 ms)."""

    def control_timestep(self) -> float:
        return 1.0 / self.task.scenario.sensors.rate_hz


class HairTask(control.Task):
    """The scenario's episode as a task.

    Args:
        scenario: A scenario with an arm.
        options: The loop's options (seed of the first episode, estimator, worker, safety mode); episode i
            uses seed + i.
        action: ``goal`` (discrete: one of the arm's goals, ``hold`` or ``auto``) or ``joint_velocity``.
        reward: The reward's weights.
        recorder: An :class:`hair.env.recording.EpisodeRecorder` (or anything with ``start(loop, episode)``,
            ``sample(loop, sensed, robot_tick)`` and ``close()``): every episode into a recording.
    """

    def __init__(self, scenario: Scenario, options: LoopOptions | None = None, action: str = "goal",
                 reward: RewardConfig | None = None, recorder=None) -> None:
        options, reward = options or LoopOptions(), reward or RewardConfig()
        if scenario.robot is None:
            raise InvalidInputError(f"scenario {scenario.name!r} has no arm: the environment needs one to act")
        if action not in ACTION_KINDS:
            raise InvalidInputError(f"action must be one of {list(ACTION_KINDS)}, got {action!r}")
        super().__init__()
        self.scenario, self.options, self.action_kind, self.reward_config = scenario, options, action, reward
        self.episodes = 0
        self.recorder = recorder
        self.loop = ClosedLoop(scenario, options)  # the first episode's, also the specs' source
        self._fresh = True
        self._read_sizes()

    # -- episode ---------------------------------------------------------------------------------
    def _read_sizes(self) -> None:
        loop = self.loop
        self.goal_names: tuple[str, ...] = tuple(loop.coworker.goal_q)
        self.estimate_labels: tuple[str, ...] = tuple(loop.estimator.labels)
        self.hands = loop.hands
        self.velocity_limit = np.asarray(loop.coworker.config.limits.velocity, float)

    def initialize_episode(self, physics: WorkcellPhysics) -> None:
        """A new loop (seed + episode number), sensed at its first sample."""
        if not self._fresh:
            options = dataclasses.replace(self.options, seed=int(self.options.seed) + self.episodes)
            self.loop = ClosedLoop(self.scenario, options)
        self._fresh = False
        self.episodes += 1
        physics.attach(self.loop)
        if self.recorder is not None:
            self.recorder.start(self.loop, self.episodes - 1)
        self._events: list = []
        self._judged = self._violations = 0
        self._counts = self._tally()
        self._reached_now = 0
        self._at_goal: set[str] = set()
        self.loop.sense()

    def reseed(self, seed: int) -> None:
        """Start the next episode from ``seed`` (Gymnasium's ``reset(seed=...)``)."""
        self.options = dataclasses.replace(self.options, seed=int(seed))
        self.episodes = 0
        self._fresh = False

    # -- actions ---------------------------------------------------------------------------------
    def action_spec(self, physics=None):
        if self.action_kind == "goal":
            return specs.DiscreteArray(len(self.goal_names) + 2, dtype=np.int64, name="goal")
        return specs.BoundedArray((len(self.velocity_limit),), np.float64, -self.velocity_limit, self.velocity_limit,
                                  name="joint_velocity")

    def command(self, action: Any) -> Command | None:
        """The loop's command for ``action`` (None: the scenario's behaviour acts), or a clear error."""
        g = len(self.goal_names)
        if self.action_kind == "goal":
            value = np.asarray(action)
            if value.shape not in ((), (1,)) or not np.issubdtype(value.dtype, np.number):
                raise InvalidInputError(f"goal action must be one integer in 0..{g + 1}, got {action!r}")
            number = float(value.reshape(-1)[0])
            if not math.isfinite(number) or number != int(number) or not 0 <= number <= g + 1:
                raise InvalidInputError(f"goal action must be an integer in 0..{g + 1} (0..{g - 1} the goals "
                                        f"{list(self.goal_names)}, {g} hold, {g + 1} auto), got {action!r}")
            k = int(number)
            if k == g + 1:
                return None
            return Command(hold=True) if k == g else Command(goal=self.goal_names[k])
        value = np.asarray(action, dtype=float) if np.size(action) else np.zeros(0)
        n = len(self.velocity_limit)
        if value.shape != (n,):
            raise InvalidInputError(f"joint_velocity action must have shape ({n},), got shape {value.shape}")
        if not np.all(np.isfinite(value)):
            raise InvalidInputError(f"joint_velocity action must be finite, got {value.tolist()}")
        over = np.abs(value) > self.velocity_limit + 1e-9
        if over.any():
            raise InvalidInputError(f"joint_velocity action {value.round(4).tolist()} exceeds the limits "
                                    f"+-{self.velocity_limit.round(4).tolist()} rad/s at joint(s) {np.flatnonzero(over).tolist()}")
        return Command(velocity=value)

    def before_step(self, action, physics: WorkcellPhysics) -> None:
        command = self.command(action)
        loop = self.loop
        if loop.done:
            return
        robot = loop.decide(command)
        self._events = robot.events
        if self.recorder is not None:
            self.recorder.sample(loop, loop.sensed, robot)

    def after_step(self, physics: WorkcellPhysics) -> None:
        loop = self.loop
        self._reached_now = sum(1 for e in self._events if e.kind == "reached")
        if not loop.done:
            loop.sense()
        elif self.recorder is not None:
            self.recorder.close()
        if self.action_kind == "joint_velocity":
            self._reached_now = self._tool_arrivals()

    def _tool_arrivals(self) -> int:
        """Goals whose hover point the tool came within ``reach_m`` of in this step (joint velocity)."""
        tool = self.loop.cell.tool_position()
        hover = self.loop.coworker.hover
        near = {g for g in self.goal_names if np.linalg.norm(tool - hover[g]) < self.reward_config.reach_m}
        new = near - self._at_goal
        self._at_goal = near
        return len(new)

    @property
    def events(self) -> list:
        """The supervisor's events of the last control step."""
        return list(self._events)

    def summary(self) -> dict[str, Any]:
        """The current episode's summary, as ``hair run`` writes it (``summary.json``)."""
        return self.loop.finish()

    # -- reward and termination ------------------------------------------------------------------
    def _tally(self) -> tuple[int, int, int]:
        """Conflicts, contact samples and violation samples so far (the judge's new verdicts counted once)."""
        cw = self.loop.coworker
        truth = cw.judge.truth
        self._violations += sum(1 for x in truth[self._judged:] if x.violation)
        self._judged = len(truth)
        return len(cw.conflicts), len(cw.judge.contacts), self._violations

    def get_reward(self, physics: WorkcellPhysics) -> float:
        counts = self._tally()
        new = [b - a for a, b in zip(self._counts, counts)]
        self._counts = counts
        r, period = self.reward_config, 1.0 / self.scenario.sensors.rate_hz
        return float(r.reached * self._reached_now - r.conflict * new[0]
                     - period * (r.contact_per_s * new[1] + r.violation_per_s * new[2]))

    def get_termination(self, physics: WorkcellPhysics) -> float | None:
        return 0.0 if self.loop.done else None

    # -- observations ----------------------------------------------------------------------------
    def observation_spec(self, physics=None) -> dict[str, specs.Array]:
        e, h, g = len(self.estimate_labels), len(self.hands), len(self.estimate_labels) - 2
        f = np.float64
        return {
            "time": specs.Array((1,), f, "time"),
            "arm_qpos": specs.Array((6,), f, "arm_qpos"),
            "arm_qvel": specs.Array((6,), f, "arm_qvel"),
            "tool_pos": specs.Array((3,), f, "tool_pos"),
            "tool_rot": specs.Array((9,), f, "tool_rot"),
            "goal_positions": specs.Array((g, 3), f, "goal_positions"),
            "estimate": specs.BoundedArray((e,), f, 0.0, 1.0, "estimate"),
            "hand_actions": specs.BoundedArray((h, len(HAND_LABELS)), f, 0.0, 1.0, "hand_actions"),
            "hmd_pos": specs.Array((3,), f, "hmd_pos"),
            "hmd_forward": specs.Array((3,), f, "hmd_forward"),
            "hand_pos": specs.Array((h, 3), f, "hand_pos"),
            "hand_seen": specs.BoundedArray((h,), f, 0.0, 1.0, "hand_seen"),
            "safety_margin": specs.BoundedArray((1,), f, -MARGIN_CLIP_M, MARGIN_CLIP_M, "safety_margin"),
        }

    def get_observation(self, physics: WorkcellPhysics) -> dict[str, np.ndarray]:
        loop = self.loop
        sensed, cell, cw = loop.sensed, loop.cell, loop.coworker
        q, dq = cell.arm_state()
        obs = sensed.sample.observation
        hands = [obs.point(side) for side in self.hands]
        actions = np.zeros((len(self.hands), len(HAND_LABELS)))
        for i, hand in enumerate(self.hands):
            actions[i, HAND_LABELS.index(sensed.actions[hand].label)] = 1.0
        guard = loop.guard
        margin = MARGIN_CLIP_M if guard is None else float(np.clip(guard.separation.margin, -MARGIN_CLIP_M, MARGIN_CLIP_M))
        return {
            "time": np.array([sensed.t]),
            "arm_qpos": np.array(q, float),
            "arm_qvel": np.array(dq, float),
            "tool_pos": np.array(cell.tool_position(), float),
            "tool_rot": np.asarray(cw.kinematics.tool_pose(q).rotation, float).reshape(9),
            "goal_positions": np.array([gl.position for gl in loop.estimator.goals], float).reshape(-1, 3),
            "estimate": np.array(sensed.estimate.probs, float),
            "hand_actions": actions,
            "hmd_pos": np.array(sensed.sample.head, float),
            "hmd_forward": np.array(sensed.sample.forward, float),
            "hand_pos": np.array([np.zeros(3) if p is None else p for p in hands], float),
            "hand_seen": np.array([p is not None for p in hands], float),
            "safety_margin": np.array([margin]),
        }
