"""The closed loop of one run, sample by sample: scripted worker -> physics -> HMD sensors -> estimator
-> robot, built once, then :meth:`ClosedLoop.sense`, :meth:`ClosedLoop.decide` and
:meth:`ClosedLoop.advance` per HMD sample, and :meth:`ClosedLoop.finish` for the summary.

``hair run`` (:func:`hair.runner.run_scenario`) records between ``decide`` and ``advance``; the learning
environment (:mod:`hair.env`) hands the observation after ``sense`` to a policy and applies its action in
``decide``. Physics steps at ``physics_dt`` (1 kHz by default); everything random is drawn from one
generator seeded by ``seed``, so two loops with the same seed (and the same commands) are identical.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from collections import defaultdict
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hair.coworker import Coworker, CoworkerTick
from hair.errors import InvalidInputError
from hair.estimation import GoalEstimator, HmdReader
from hair.estimation.metrics import reach_metrics, score_reaches, state_segments
from hair.human.model import resolve_human
from hair.robot.safety import SafetyTick
from hair.scenario import Scenario
from hair.sim.layout import load_layout
from hair.sim.rig_arm import RigArms
from hair.sim.sensors import HmdSensors, SensorSample
from hair.sim.survey import SurveyConfig
from hair.sim.survey import survey as survey_cell
from hair.sim.workcell import Workcell
from hair.types import Action, Estimate, Observation

__all__ = ["ClosedLoop", "Command", "LoopOptions", "Sensed", "Stages"]

STAGES = ("sensors", "estimator", "robot", "recording", "script", "physics")
"""The stages a loop's time is split into (``summary["timing_s"]``, plus ``other``)."""


@dataclass(frozen=True)
class LoopOptions:
    """How a scenario is run: the seed, the estimator (``preset`` and ``params``), the worker's motion
    (``human``: ``ideal`` or ``measured``, None: the scenario's), the safety layer's mode (None: the
    scenario's) and a survey of the cell first (None: the scenario's own)."""

    seed: int = 0
    preset: str = "hair"
    params: dict[str, Any] = field(default_factory=dict)
    human: str | None = None
    safety: str | None = None
    survey: SurveyConfig | None = None

    def __post_init__(self) -> None:
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise InvalidInputError(f"seed must be an integer >= 0, got {self.seed!r}")


@dataclass
class Sensed:
    """What the loop knows after sensing sample ``k``: the HMD sample, the estimator's reading of it and
    the robot's side (None without an arm)."""

    k: int
    t: float
    sample: SensorSample
    estimate: Estimate
    actions: dict[str, Action]
    robot: Any = None  # the coworker's RobotTick


@dataclass(frozen=True)
class Command:
    """What a policy tells the arm at one sample instead of the scenario's behaviour: a goal to go to
    (``goal``), to hold (``hold``: no new goal), or joint velocities (``velocity``, rad/s)."""

    goal: str | None = None
    hold: bool = False
    velocity: np.ndarray | None = None


class Stages:
    """Wall time per stage of a loop: each :meth:`lap` adds the time since the previous lap (or since
    the start) to its stage."""

    def __init__(self, timing: dict[str, float]) -> None:
        self.timing, self.last = timing, time.perf_counter()

    def lap(self, stage: str) -> None:
        now = time.perf_counter()
        self.timing[stage] += now - self.last
        self.last = now


def _latency_assumed(scenario: Scenario) -> Scenario:
    """A layer that acts must assume at least the hand tracking's latency: where the sensors lag longer
    than the layer assumes, the assumption is raised to theirs, and a line says so (never the reverse:
    a layer told the tracking is faster than it is would place its stops too late)."""
    robot = scenario.robot
    if robot is None or robot.safety.mode == "off":
        return scenario
    lag, assumed = scenario.sensors.hand_latency_s, robot.safety.latency_s
    if lag <= assumed + 1e-12:
        return scenario
    print(f"hair: the hand tracking lags {lag * 1000:.0f} ms (sensors hand_latency_s) but the safety layer assumed "
          f"{assumed * 1000:.0f} ms (safety latency_s): the layer now assumes {lag * 1000:.0f} ms",
          file=sys.stderr, flush=True)
    return dataclasses.replace(scenario, robot=dataclasses.replace(
        robot, safety=dataclasses.replace(robot.safety, latency_s=lag)))


class ClosedLoop:
    """One run of ``scenario`` under ``options``, advanced one HMD sample at a time.

    Per sample: :meth:`sense` (read the HMD, update the estimate, pose the ghost and take the robot's
    measures), :meth:`decide` (the supervisor's turn, or a policy's :class:`Command`, then the safety
    layer's), :meth:`advance` (pose the worker for the next sample and step the physics to it).
    """

    def __init__(self, scenario: Scenario, options: LoopOptions = LoopOptions()) -> None:
        self.wall0 = time.perf_counter()
        if options.safety is not None:
            if scenario.robot is None:
                raise InvalidInputError(f"safety {options.safety!r}: scenario {scenario.name!r} has no arm")
            robot = scenario.robot
            scenario = dataclasses.replace(scenario, robot=dataclasses.replace(
                robot, safety=dataclasses.replace(robot.safety, mode=options.safety)))
        scenario = _latency_assumed(scenario)
        self.scenario, self.options = scenario, options
        self.layout = load_layout(scenario.layout)
        # One seed, independent streams: the sensor noise does not shift when the robot draws a goal.
        sensor_seed, robot_seed, survey_seed, human_seed, arms_seed = np.random.SeedSequence(options.seed).spawn(5)
        self.human = resolve_human(scenario.human if options.human is None else options.human).name
        self.motion = scenario.motion(self.layout, self.human, np.random.default_rng(human_seed))
        self.two_hands = self.motion.left is not None
        self.cell = Workcell(self.layout, scenario.physics_dt, ghost=scenario.robot is not None,
                             left_hand=self.two_hands)
        self.cell.arms = (RigArms.drawn(np.random.default_rng(arms_seed)) if scenario.elbow_swivel_deg is None
                          else RigArms(scenario.elbow_swivel_deg))  # the worker's own elbows
        survey = options.survey if options.survey is not None else scenario.survey
        self.surveyed = None if survey is None else survey_cell(self.cell, survey, np.random.default_rng(survey_seed))
        goals = self.layout.goals if self.surveyed is None else self.surveyed.goals
        self.hands = ("right", "left") if self.two_hands else ("right",)
        self.reader = HmdReader(GoalEstimator(goals, preset=options.preset, **options.params), self.two_hands,
                                self.hands)
        self.estimator = self.reader.estimator
        self.sensors = HmdSensors(scenario.sensors, np.random.default_rng(sensor_seed))
        self.coworker: Coworker | None = None
        if scenario.robot is not None:
            perceived = {} if self.surveyed is None else {
                "T_world_base": self.surveyed.T_world_base,
                "goal_points": {g.id: g.position for g in self.surveyed.goals}}
            self.coworker = Coworker(self.cell, scenario.robot, np.random.default_rng(robot_seed),
                                     rate_hz=scenario.sensors.rate_hz, **perceived)
        rate, dt = scenario.sensors.rate_hz, scenario.physics_dt
        self.dt = dt
        self.n = math.floor(self.motion.duration * rate + 1e-9) + 1
        self.step_at = [round(k / rate / dt) for k in range(self.n + 1)]  # physics step of each HMD sample
        self.k = 0
        self.timing: dict[str, float] = defaultdict(float)
        self.estimates: list[Estimate] = []
        self.observations: list[Observation] = []
        self.truth: list[str | None] = []
        self.actions: dict[str, list[Action]] = {h: [] for h in self.hands}
        self.action_truth: dict[str, list[str | None]] = {h: [] for h in self.hands}
        self.guard: SafetyTick | None = None
        self.state = self.motion.state(0.0)
        self.cell.pose_human(self.state, forward=True)

    @property
    def t(self) -> float:
        """The time of the current sample [s]."""
        return self.step_at[self.k] * self.dt

    @property
    def done(self) -> bool:
        """Whether every sample has been sensed and advanced past."""
        return self.k >= self.n

    def sense(self) -> Sensed:
        """Read sample ``k`` (the physics is at its time): the HMD sample, the estimate and hand actions,
        and with an arm the ghost, hologram and robot measures."""
        t, state, motion = self.t, self.state, self.motion
        clock = Stages(self.timing)
        hands = state.hands()  # by hand: (palm centre, whether the script lets it be seen)
        sample = self.sensors.read(t, self.cell, {side: seen for side, (_, seen) in hands.items()})
        clock.lap("sensors")
        reading = self.reader.update(sample.observation, head=sample.head)  # the hand actions see the head always
        self.estimates.append(reading.estimate)
        self.observations.append(sample.observation)
        self.truth.append(state.truth)
        for hand in self.hands:
            self.actions[hand].append(reading.actions[hand])
            self.action_truth[hand].append(motion.pose_name_at(t, hand))
        clock.lap("estimator")  # the goal estimate and the hand actions (HmdReader)
        robot = None
        if self.coworker is not None:
            head, head_rot = self.cell.hmd_pose()
            robot = self.coworker.observe(t, head, head_rot, {side: at for side, (at, _) in hands.items()})
        clock.lap("robot")
        self.sensed = Sensed(self.k, t, sample, reading.estimate, reading.actions, robot)
        return self.sensed

    def decide(self, command: Command | None = None) -> CoworkerTick | None:
        """The robot's turn at the sensed sample: the scenario's behaviour (``command`` None) or the
        policy's command (the stop gesture still stops the arm), then the safety layer, which has the last
        word. Returns the coworker's tick (events, the safety layer's tick, the plan if it changed); None
        without an arm."""
        if self.coworker is None:
            if command is not None:
                raise InvalidInputError(f"scenario {self.scenario.name!r} has no arm to command")
            return None
        clock = Stages(self.timing)
        sensed = self.sensed
        tick = self.coworker.act(sensed.t, sensed.estimate, sensed.actions, sensed.sample,
                                 self.step_at[self.k + 1] * self.dt, command)
        self.guard = tick.guard
        clock.lap("robot")
        return tick

    def advance(self) -> None:
        """Pose the worker for the next sample and step the physics to it. The last substep's forward
        pass leaves every site where the HMD reads it (the fingers' joint angles lag by one substep)."""
        k = self.k
        clock = Stages(self.timing)
        if k + 1 < self.n:
            self.state = self.motion.state(self.step_at[k + 1] * self.dt)
            self.cell.pose_human(self.state)
        clock.lap("script")
        steps = self.step_at[k + 1] - self.step_at[k]
        if self.coworker is None:
            self.cell.step(steps)
        else:
            self.coworker.drive(self.t, steps, self.dt)
        clock.lap("physics")
        self.k += 1

    def tick(self, command: Command | None = None) -> tuple[Sensed, CoworkerTick | None]:
        """:meth:`sense`, :meth:`decide` and :meth:`advance` of one sample."""
        sensed = self.sense()
        robot = self.decide(command)
        self.advance()
        return sensed, robot

    def finish(self, status: str = "ok", error: str | None = None) -> dict[str, Any]:
        """The run's summary (as ``summary.json`` holds it) up to the last sensed sample."""
        wall = time.perf_counter() - self.wall0
        timing = dict(self.timing)
        timing["other"] = wall - sum(timing.values())
        summary = _summary(self, wall, timing)
        for hand in self.hands:  # the right (or only) hand's keys bare, the other's prefixed: left_...
            part = _action_summary(self.actions[hand], self.action_truth[hand], self.motion, hand)
            summary.update(part if hand == "right" else {f"{hand}_{k}": v for k, v in part.items()})
        summary["status"] = status
        summary["human"] = self.human
        if error:
            summary["error"] = error
        if self.surveyed is not None:
            summary["survey"] = self.surveyed.summary(self.layout)
        if self.coworker is not None and self.coworker.ticks:
            summary["robot"] = self.coworker.summary()
            summary["safety"] = self.coworker.safety_summary()
        return summary


def _summary(loop: ClosedLoop, wall: float, timing: dict[str, float]) -> dict[str, Any]:
    scenario, estimator, motion, estimates, cell = loop.scenario, loop.estimator, loop.motion, loop.estimates, loop.cell
    times = [e.t for e in estimates]
    states = [e.state for e in estimates]
    sim_time = cell.time
    segments = state_segments(times, states)
    per_state: dict[str, float] = defaultdict(float)
    for seg in segments:
        per_state[seg.state] += seg.t_end - seg.t_start
    done = times[-1] if times else -1.0
    done_reaches = [r for r in motion.reaches if r.t_end <= done + 1e-9]
    # Scored from each reach's onset (the hand left where it rested); two-hand runs from the scripted start.
    one_hand = motion.left is None
    reaches = score_reaches(times, states, done_reaches,
                            hands=[o.hand for o in loop.observations] if one_hand else None,
                            goals=np.array([g.position for g in estimator.goals]) if one_hand else None)
    if motion.left is not None:  # which hand made each reach
        for row, reach in zip(reaches, [r for r in done_reaches if r.goal is not None]):
            row["hand"] = reach.hand
    g = len(estimator.goal_ids)
    leading = np.array([e.probs[:g] for e in estimates]).argmax(axis=1) if g and estimates else np.zeros(len(estimates))
    return {
        "status": "ok",
        "scenario": scenario.name,
        "description": scenario.summary_line,
        "layout": scenario.layout,
        "seed": loop.options.seed,
        "preset": estimator.preset,
        "estimator": dataclasses.asdict(estimator.params),
        "goals": list(estimator.goal_ids),
        "physics_dt_s": scenario.physics_dt,
        "sensors": dataclasses.asdict(scenario.sensors),
        "samples": len(estimates),
        "sim_time_s": round(sim_time, 6),
        "wall_time_s": round(wall, 6),
        "real_time_factor": round(sim_time / wall, 2) if wall > 0 else None,
        "timing_s": {k: round(v, 6) for k, v in timing.items()},
        "time_in_state_s": {k: round(v, 6) for k, v in sorted(per_state.items())},
        # How often the goal with the highest probability changes: the "jumping" of the paper's goal
        # curves (Fig. alpha), whether or not that goal is the MAP state.
        "leading_goal_switches": int((np.diff(leading) != 0).sum()),
        "states": [[round(s.t_start, 6), round(s.t_end, 6), s.state] for s in segments],
        "ground_truth": [[round(a, 6), round(b, 6), g] for a, b, g in motion.truth_segments()],
        "reaches": reaches,
        "metrics": reach_metrics(reaches),
        "mujoco_warnings": cell.warnings(),
    }


def _action_summary(actions: list[Action], truth: list[str | None], motion, hand: str = "right") -> dict[str, Any]:
    """The hand actions as segments; how often the label matched the scripted pose (samples where the
    hand was seen and held a named pose, not between two, and no flinch overrode the shape); the flinches;
    and per scripted pose change, the delay from the hand starting to form the pose to the first sample
    labelled with it (None if none is before the next change)."""
    segments = state_segments([a.t for a in actions], [a.label for a in actions])
    scored = [(a.label, g) for a, g in zip(actions, truth) if a.seen and g is not None and not a.flinch]
    times = np.array([a.t for a in actions])
    latency: dict[str, list[float | None]] = defaultdict(list)
    timeline = motion.timeline(hand)
    changes = [(p[0], name) for p, name in zip(timeline.poses, timeline.pose_names)]
    for k, (t0, name) in enumerate(changes):
        t_next = changes[k + 1][0] if k + 1 < len(changes) else math.inf
        hit = next((a.t for a in actions[int(np.searchsorted(times, t0 - 1e-9)):] if a.t >= t_next or a.label == name), None)
        latency[name].append(None if hit is None or hit >= t_next else round(hit - t0, 4))
    return {
        "actions": [[round(s.t_start, 6), round(s.t_end, 6), s.state] for s in segments],
        "action_accuracy": round(sum(lab == g for lab, g in scored) / len(scored), 4) if scored else None,
        "action_latency_s": dict(latency),
        "flinches": [round(a.t, 6) for k, a in enumerate(actions) if a.flinch and (k == 0 or not actions[k - 1].flinch)],
    }
