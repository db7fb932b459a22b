"""The arm in the loop: the supervisor's schedule driving the workcell's arm, its ghost and the goal
hologram, and the robot-side measures of a run (conflicts, distances, latencies, tracking error).

This is glue between hair.robot (which never sees MuJoCo) and hair.sim (which never plans).
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hair.estimation.actions import one_action, pointed_goal
from hair.robot.cue import SoundCue, spatial_cue
from hair.robot.gestures import Gestures
from hair.robot.goals import arm_goals
from hair.robot.guarding import guard_turn
from hair.robot.judge import AT_REST_RAD_S, SafetyJudge
from hair.robot.kinematics import ArmKinematics
from hair.robot.measures import robot_summary, safety_summary
from hair.robot.modes import ArmMode
from hair.robot.planning import JointState
from hair.robot.safety import SafetyLayer, SafetyTick
from hair.robot.schedule import ArmSchedule, Hold
from hair.robot.supervisor import RobotConfig, Supervisor
from hair.robot.ur5 import HOME_QPOS
from hair.sim.workcell import Workcell
from hair.types import HMD_RATE_HZ, Action, Estimate

__all__ = ["PLAN_EVENTS", "Coworker", "CoworkerTick", "RobotTick"]



PLAN_EVENTS = ("chosen", "yielded", "cleared", "held", "stopped")
"""The supervisor's events that change the arm's plan."""


@dataclass
class CoworkerTick:
    """The robot's decision at one HMD sample: the supervisor's events, the safety layer's tick, and
    whether an event changed the plan (then :meth:`Coworker.planned_tool_path` draws it)."""

    events: list
    guard: SafetyTick
    plan_changed: bool = False


@dataclass
class RobotTick:
    """The robot's side of one HMD sample, for the recorder and the measures."""

    t: float
    q: np.ndarray
    q_ref: np.ndarray
    ghost_q: np.ndarray
    tool: np.ndarray
    goal: str | None
    hologram: np.ndarray | None
    cue: SoundCue | None
    hand_distance: float
    dq: np.ndarray | None = None  # the arm's measured joint speeds [rad/s] (q beside them)


@dataclass
class Coworker:
    """Supervisor + schedule + kinematics for one workcell."""

    cell: Workcell
    config: RobotConfig
    rng: np.random.Generator
    ticks: list[RobotTick] = field(default_factory=list)
    T_world_base: np.ndarray | None = None  # the base pose the arm plans with (None: the true mount)
    goal_points: dict[str, np.ndarray] | None = None  # goal points it plans to (None: the layout's)
    rate_hz: float = HMD_RATE_HZ  # the HMD's sample rate (the safety layer's period)

    def __post_init__(self) -> None:
        if self.T_world_base is None:
            self.T_world_base = np.eye(4)
            self.T_world_base[:3, :3], self.T_world_base[:3, 3] = self.cell.mount_rot, self.cell.mount_pos
        self.kinematics = ArmKinematics(self.T_world_base)
        points = self.goal_points or {o.name: np.array(o.grasp_point) for o in self.cell.layout.objects}
        self._goal_points = {name: np.asarray(p, float) for name, p in points.items()}
        self.hover, self.goal_q, self.retreat_q = arm_goals(self.kinematics, self._goal_points, self.config.hover_m,
                                                            self.config.goals)
        self.schedule = ArmSchedule(JointState.at_rest(HOME_QPOS))
        self.supervisor = Supervisor(self.config, self.goal_q, self.schedule, self.rng, self._in_the_way,
                                     self.retreat_q)
        self._estimates: list[str] = []
        self.gestures = Gestures(self.supervisor, self.config, {g: p for g, p in self._goal_points.items()
                                                                 if g in self.goal_q})
        self._conflict_on: dict[str, bool] = {}
        self.conflicts: list[dict[str, Any]] = []
        # The safety layer acts on what the HMD measured, with the base pose the arm plans with; a twin
        # in mode "off" judges it against the true poses (no latency, no tracking error, the true base).
        hands = ("right", "left") if self.cell.left_hand else ("right",)
        cfg = self.config.safety
        self.safety = SafetyLayer(cfg, self.config.limits, self.rate_hz, self.T_world_base, hands)
        true_base = np.eye(4)
        true_base[:3, :3], true_base[:3, 3] = self.cell.mount_rot, self.cell.mount_pos
        self.judge = SafetyJudge(cfg, self.config.limits, self.rate_hz, true_base, hands)
        self.safety_ticks: list[SafetyTick] = []
        self.safety_cost_s: list[float] = []

    def _in_the_way(self, q: np.ndarray, goal: str) -> bool:
        """Whether the tool at joint angles q lies within the conflict zone of ``goal``."""
        tool = self.kinematics.tool_pose(q).translation
        grasp = self._goal_points[goal]
        return bool(np.linalg.norm(tool - grasp) < self.config.conflict_radius_m)

    def decide(self, t: float, estimate: Estimate, actions: Mapping[str, Action] | None = None,
               hands: Mapping[str, np.ndarray | None] | None = None, command=None) -> list:
        """One HMD tick of the supervisor; returns the events it raised. With ``actions`` (by hand), the
        worker's stop gesture or a flinch stops the arm first (``stop_gesture``), and a goal pointed at for
        ``point_hold_s`` is handed to the supervisor (which follows it in ``assist`` mode); with both hands
        tracked, either hand's gesture counts (:func:`either_hand`).
        ``hands``: the hand points the HMD measured, by hand (None while lost); a goal a hand is within
        ``conflict_radius_m`` of is occupied (``avoid_hands``), and ``yield`` keeps away from it as from
        the estimated goal (a hand resting on a part while the gaze or the other hand moves on).
        ``command`` (a :class:`hair.loop.Command`): a policy chooses instead of the behaviour; the stop
        gesture still stops the arm."""
        action = one_action(actions or {})
        hands = list((hands or {}).values())
        before = len(self.supervisor.events)
        if action is not None and self.config.stop_gesture:
            self.gestures.gesture(t, action)
        if command is None:
            pointed = None if action is None else pointed_goal(action.ray, self.gestures.goal_points)
            self.supervisor.tick(t, estimate, self.gestures.pointing(t, pointed), self._occupied(hands, estimate))
        else:
            self.supervisor.command(t, None if command.hold else command.goal, command.velocity, 1.0 / self.rate_hz)
        self._estimates.append(estimate.state)
        return self.supervisor.events[before:]

    def act(self, t: float, estimate: Estimate, actions: dict[str, Action], sample, next_t: float,
            command=None, measured: JointState | None = None) -> CoworkerTick:
        """The robot's turn at one HMD sample (``sample``: what the HMD measured, a SensorSample): the
        supervisor (or a policy's ``command``, :meth:`decide`), then the safety layer (:meth:`guard`; on a
        real arm's ``measured`` state, if given, instead of the plan's)."""
        obs = sample.observation
        before = len(self.supervisor.events)
        self.decide(t, estimate, actions, {side: obs.point(side) for side in sample.keypoints}, command=command)
        guard = self.guard(t, sample.head, sample.forward, sample.keypoints, next_t=next_t, measured=measured)
        events = self.supervisor.events[before:]
        return CoworkerTick(events, guard, any(e.kind in PLAN_EVENTS for e in events))

    def _occupied(self, hands: Sequence[np.ndarray | None], estimate: Estimate | None = None) -> list[str]:
        """The goals a measured hand is within the conflict radius of (none without ``avoid_hands``),
        and with ``keep_clear_m`` those near the path from a hand to the estimated goal."""
        cfg = self.config
        out = []
        if cfg.avoid_hands:
            r = cfg.conflict_radius_m
            out = [goal for goal, point in self._goal_points.items()
                   if any(h is not None and np.linalg.norm(h - point) < r for h in hands)]
        target = None if estimate is None else self._goal_points.get(estimate.goal or "")
        if cfg.keep_clear_m > 0 and target is not None:
            for h in hands:
                if h is None:
                    continue
                seg = target - h
                for goal, point in self._goal_points.items():
                    u = min(max(float((point - h) @ seg) / max(float(seg @ seg), 1e-12), 0.0), 1.0)
                    if goal not in out and np.linalg.norm(point - (h + u * seg)) < cfg.keep_clear_m:
                        out.append(goal)
        return [goal for goal in out if goal in self.goal_q]  # the supervisor weighs only goals it works at

    def guard(self, t: float, head: np.ndarray, forward: np.ndarray, keypoints: dict[str, np.ndarray | None],
              next_t: float | None = None, measured: JointState | None = None) -> SafetyTick:
        """The safety layer's turn, after the supervisor's: measure the separation from what the HMD
        measured (``keypoints`` by hand, None while lost) against the plan up to the next sample
        (``next_t``, default one HMD period on), and stop, resume or re-scale the arm; ``measured``: a real
        arm's joint state (:func:`hair.robot.guarding.guard_turn`). The layer has the last word: nothing
        the supervisor plans escapes it."""
        t0 = time.perf_counter()
        tick = guard_turn(self.safety, self.supervisor, t, head, forward, keypoints, next_t, measured)
        self.safety_cost_s.append(time.perf_counter() - t0)
        self.safety_ticks.append(tick)
        return tick

    def _judge_separation(self, t: float) -> None:
        """The judge's turn (:class:`~hair.robot.judge.SafetyJudge`): the true poses of the simulator's
        worker and arm, and whether a protective stop at the layer's limits is under way."""
        cell = self.cell
        head, rot = cell.hmd_pose()
        hands = {"right": cell.keypoints()}
        if cell.left_hand:
            hands["left"] = cell.keypoints(left=True)
        q, dq = cell.arm_state()
        _start, seg = self.schedule.segment(t)
        # A protective stop under way is no violation; a stop at softer limits (a gesture's, begun before
        # the layer asked for one) is: the layer's S_s assumes its own stop limits.
        braking = self.supervisor.stopped_by("safety") and (seg.kind == "hold" or getattr(seg, "protective", False))
        self.judge.judge(t, head, rot[:, 0], hands, q, dq, self.schedule.state(t),
                         self.schedule.state(t + self.judge.period).q, braking, cell.arm_poses)

    def planned_tool_path(self, samples: int = 40) -> np.ndarray:
        """The tool's path along the latest scheduled trajectory [m], shape (samples, 3)."""
        _start, seg = self.schedule.segment(float("inf"))
        ts = np.linspace(0.0, seg.duration, samples)
        return np.array([self.kinematics.tool_pose(seg.at(x).q).translation for x in ts])

    def drive(self, t0: float, steps: int, dt: float) -> None:
        """Advance the physics ``steps`` steps from ``t0``, the servos tracking the schedule: each segment's
        servo targets for the steps it spans computed at once, then stepped (a hold in one MuJoCo call)."""
        cell, schedule = self.cell, self.schedule
        k = 0
        while k < steps:
            start, seg = schedule.segment(t0 + k * dt)
            later = schedule.after(t0 + k * dt)
            n = 1
            while k + n < steps and not (later and t0 + (k + n) * dt >= later[0][0]):
                n += 1  # the steps before the next segment starts, on the same clock as schedule.segment
            if isinstance(seg, Hold):  # constant reference
                cell.command_arm(seg.final.q, seg.final.dq)
                cell.step(n)
            else:
                cell.follow(*seg.states([t0 + j * dt - start for j in range(k, k + n)]))
            k += n

    def observe(self, t: float, head: np.ndarray, head_rot: np.ndarray, palms: Mapping[str, np.ndarray]) -> RobotTick:
        """After the physics reached ``t``: pose the ghost and the hologram, take the robot's measures
        (a conflict is any hand, ``palms`` by hand, at the arm's goal)."""
        cell = self.cell
        ghost_q = self.schedule.state(t + self.config.preview_s).q
        if cell.ghost is not None:
            cell.ghost.pose(cell.data, ghost_q)
        goal = self.supervisor.goal
        holo = self.hover[goal] if goal is not None and self.supervisor.mode != ArmMode.HOLDING else None
        cell.place_hologram(holo)
        q, dq = cell.arm_state()
        tick = RobotTick(t, q, self.schedule.state(t).q, ghost_q, cell.tool_position(), goal, holo,
                         None if holo is None else spatial_cue(head, head_rot, holo), cell.hand_robot_distance(), dq)
        self.ticks.append(tick)
        self._check_conflicts(t, list(palms.values()), tick.tool)
        self._judge_separation(t)
        limb = min(tick.hand_distance, cell.forearm_arm_distance()) < 0.0  # MuJoCo's narrow phase: a contact
        body = cell.body_contacts()  # the rig's torso, shoulders, neck, head
        if limb or body:
            moving = float(np.abs(cell.arm_state()[1]).max()) >= AT_REST_RAD_S
            if limb:
                self.judge.contact(t, moving)
            for region, speed in body:
                self.judge.body_contact(t, region, speed, moving)
        return tick

    def forget(self, keep: int) -> None:
        """Drop all but the last ``keep`` per-sample records (ticks, the layer's and the judge's), so a
        live cell that runs for hours keeps a bounded memory; the run's measures then cover only those."""
        for records in (self.ticks, self.safety_ticks, self.safety_cost_s, self._estimates, self.judge.truth):
            del records[:-keep]

    def _check_conflicts(self, t: float, palms: list[np.ndarray], tool: np.ndarray) -> None:
        r = self.config.conflict_radius_m
        for obj in self.cell.layout.objects:
            g = np.array(obj.grasp_point)
            on = bool(np.linalg.norm(tool - g) < r and any(np.linalg.norm(p - g) < r for p in palms))
            if on and not self._conflict_on.get(obj.name, False):
                self.conflicts.append({"t": round(t, 6), "goal": obj.name})
            self._conflict_on[obj.name] = on

    # -- measures (hair.robot.measures) ---------------------------------------------------------
    def summary(self) -> dict[str, Any]:
        """The robot's measures of the run (``summary.json``'s ``robot``): :func:`robot_summary`."""
        return robot_summary(self)

    def safety_summary(self) -> dict[str, Any]:
        """The run's safety measures (``summary.json``'s ``safety``): :func:`safety_summary`."""
        return safety_summary(self)
