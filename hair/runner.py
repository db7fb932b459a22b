"""The closed loop: scripted worker -> physics -> HMD sensors -> estimator, with a run summary.

Physics steps at ``physics_dt`` (1 kHz by default); the worker is posed, the sensors read and the
estimator updated at the HMD rate. Everything random is drawn from one generator seeded by ``seed``,
so two runs with the same seed give identical estimates.
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from hair.coworker import Coworker
from hair.errors import InvalidInputError
from hair.estimation import GoalEstimator, HmdReader
from hair.estimation.metrics import reach_metrics, score_reaches, state_segments
from hair.human_model import resolve_human
from hair.outputs import atomic_write_text
from hair.record import RecordConfig, Recorder
from hair.robot.cue import write_cue_wav
from hair.scenario import Scenario
from hair.sim.layout import load_layout
from hair.sim.render import Camera
from hair.sim.sensors import HmdSensors
from hair.sim.workcell import Workcell
from hair.survey import SurveyConfig
from hair.survey import survey as survey_cell
from hair.trace import (
    LabelledReach,
    write_estimates,
    write_goals,
    write_reaches,
    write_trace,
)
from hair.types import Action, Estimate, Goal, Observation

__all__ = ["RunResult", "run_scenario", "write_run"]


@dataclasses.dataclass
class RunResult:
    """What a run produced: per-sample estimates and observations, ground truth, and the summary."""

    estimates: list[Estimate]
    observations: list[Observation]
    truth: list[str | None]
    summary: dict[str, Any]
    coworker: Coworker | None = None
    actions: list[Action] = dataclasses.field(default_factory=list)
    goals: tuple[Goal, ...] = ()  # the goal points the estimator used (detected ones after a survey)
    left_actions: list[Action] = dataclasses.field(default_factory=list)  # the left hand's, if the worker has one


def _progress(k: int, n: int, start: float) -> None:
    if k % 60 == 0 or k == n - 1:
        width = 30
        done = int(width * (k + 1) / n)
        sys.stderr.write(f"\r  [{'#' * done}{'.' * (width - done)}] {k + 1}/{n} samples, {time.perf_counter() - start:.1f} s")
        if k == n - 1:
            sys.stderr.write("\n")
        sys.stderr.flush()


def run_scenario(
    scenario: Scenario,
    seed: int = 0,
    preset: str = "hair",
    params: dict[str, Any] | None = None,
    out: str | Path | None = None,
    progress: bool = False,
    record: bool | str | Path = True,
    record_config: RecordConfig | None = None,
    spawn: bool = False,
    pace: float | None = None,
    connect: str | int | None = None,
    survey: SurveyConfig | None = None,
    human: str | None = None,
    safety: str | None = None,
) -> RunResult:
    """Run ``scenario`` headless.

    Args:
        scenario: What to run.
        seed: Seed of every random draw.
        preset, params: The estimator.
        out: Folder for summary.json, estimates.csv, trace.csv (and recording.rrd); None writes nothing.
        progress: Show a progress bar on stderr.
        record: True: ``out/recording.rrd`` (when ``out`` is given); a path: record there; False: no recording.
        record_config: Image rate and batching of the recording.
        spawn: Also stream the recording to a spawned Rerun viewer.
        pace: Run at most this many times faster than real time (1.0: real time, for watching live).
        connect: Also stream the recording to a running Rerun viewer or server (a gRPC URL or a port).
        survey: Survey the cell first (:mod:`hair.survey`) and run on what the HMD perceived: detected
            goals for the estimator, the referenced base and detected goals for the arm. Default: the
            scenario's own ``survey`` (None: the true poses).
        human: How the worker moves, ``ideal`` or ``measured`` (:mod:`hair.human_model`); None: the
            scenario's own.
        safety: The safety layer's mode (``off``, ``stop``, ``scale``: :mod:`hair.robot.safety`); None:
            the scenario's own. Only for scenarios with an arm.

    An interruption (Ctrl-C) or a failure still writes the summary, marked ``interrupted`` or ``failed``
    with the error, and closes the recording with everything up to that moment; then it is re-raised.
    """
    wall0 = time.perf_counter()
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InvalidInputError(f"seed must be an integer >= 0, got {seed!r}")
    if pace is not None and not (math.isfinite(pace) and pace > 0):
        raise InvalidInputError(f"pace must be a speed-up > 0, got {pace!r}")
    if safety is not None:
        if scenario.robot is None:
            raise InvalidInputError(f"safety {safety!r}: scenario {scenario.name!r} has no arm")
        robot = scenario.robot
        scenario = dataclasses.replace(scenario, robot=dataclasses.replace(
            robot, safety=dataclasses.replace(robot.safety, mode=safety)))
    try:
        layout = load_layout(scenario.layout)
        # One seed, independent streams: the sensor noise does not shift when the robot draws a goal.
        sensor_seed, robot_seed, survey_seed, human_seed = np.random.SeedSequence(seed).spawn(4)
        human = resolve_human(scenario.human if human is None else human).name
        motion = scenario.motion(layout, human, np.random.default_rng(human_seed))
        two_hands = motion.left is not None
        cell = Workcell(layout, scenario.physics_dt, ghost=scenario.robot is not None, left_hand=two_hands)
        survey = survey if survey is not None else scenario.survey
        surveyed = None if survey is None else survey_cell(cell, survey, np.random.default_rng(survey_seed))
        goals = layout.goals if surveyed is None else surveyed.goals
        reader = HmdReader(GoalEstimator(goals, preset=preset, **(params or {})), two_hands,
                           ("right", "left") if two_hands else ("right",))
        estimator = reader.estimator
        sensors = HmdSensors(scenario.sensors, np.random.default_rng(sensor_seed))
        coworker = None
        if scenario.robot is not None:
            perceived = {} if surveyed is None else {
                "T_world_base": surveyed.T_world_base, "goal_points": {g.id: g.position for g in surveyed.goals}}
            coworker = Coworker(cell, scenario.robot, np.random.default_rng(robot_seed), rate_hz=scenario.sensors.rate_hz,
                                **perceived)
    except (Exception, KeyboardInterrupt) as exc:
        if out is not None:  # say what failed (or that it was interrupted) even when nothing ran
            Path(out).mkdir(parents=True, exist_ok=True)
            failed = ({"status": "interrupted", "error": "interrupted while setting up"}
                      if isinstance(exc, KeyboardInterrupt) else {"status": "failed", "error": f"{type(exc).__name__}: {exc}"})
            failed.update({"scenario": scenario.name, "seed": seed})
            atomic_write_text(Path(out) / "summary.json", json.dumps(failed, indent=2) + "\n")
        raise
    rrd = None
    if record is not False and record is not None:
        rrd = Path(record) if not isinstance(record, bool) else (None if out is None else Path(out) / "recording.rrd")
    live = spawn or connect is not None
    recorder = camera = None
    rate, dt = scenario.sensors.rate_hz, scenario.physics_dt
    n = math.floor(motion.duration * rate + 1e-9) + 1
    step_at = [round(k / rate / dt) for k in range(n + 1)]  # physics step index of each HMD sample
    timing: dict[str, float] = defaultdict(float)
    clock = time.perf_counter
    estimates: list[Estimate] = []
    observations: list[Observation] = []
    truth: list[str | None] = []
    actions: list[Action] = []
    action_truth: list[str | None] = []
    left_actions: list[Action] = []
    left_truth: list[str | None] = []
    status, error = "ok", None
    next_image = 0.0
    loop0 = clock()
    try:  # from here on, an interruption or failure still writes the summary and closes the recording
        if rrd is not None or live:
            recorder = Recorder(rrd, spawn=spawn, config=record_config, connect=connect)
            recorder.scene(cell, estimator.labels, title=scenario.name, safety=coworker is not None)
            if recorder.config.images_hz > 0:
                camera = Camera(cell, "human/hmd", *recorder.config.image_size)
            loop0 = clock()  # --pace counts from the first sample
        # Sample k is read at physics step step_at[k]. The worker is posed for the next sample before the
        # physics advances to it; the last substep's forward pass then leaves every site where the HMD
        # reads it (the fingers' joint angles lag by one substep, 1 ms by default).
        if recorder is not None and surveyed is not None:
            recorder.survey(surveyed)
        state = motion.state(0.0)
        cell.pose_human(state, forward=True)
        for k in range(n):
            t = step_at[k] * dt
            t1 = clock()
            sample = sensors.read(t, cell, state.tracked, state.left_tracked)
            t2 = clock()
            reading = reader.update(sample.observation, head=sample.head)  # the hand actions see the head always
            estimate, action, left_action = reading.estimate, reading.actions["right"], reading.actions.get("left")
            if left_action is not None:
                left_actions.append(left_action)
                left_truth.append(motion.pose_name_at(t, "left"))
            estimates.append(estimate)
            observations.append(sample.observation)
            truth.append(state.truth)
            actions.append(action)
            action_truth.append(motion.pose_name_at(t))
            t3 = clock()
            if coworker is not None:
                head, head_rot = cell.hmd_pose()
                tick = coworker.observe(t, head, head_rot, state.hand_pos, state.left_pos)
                obs = sample.observation
                events = coworker.decide(t, estimate, action, left_action, (obs.hand, obs.left_hand))
                before = len(coworker.supervisor.events)
                guard = coworker.guard(t, sample.head, sample.forward,
                                       {"right": sample.keypoints, "left": sample.left_keypoints},
                                       next_t=step_at[k + 1] * dt)
                events = events + coworker.supervisor.events[before:]
                if recorder is not None:
                    recorder.robot(t, tick.goal, tick.hologram)
                    recorder.safety(t, guard.separation, guard.scale)
                    for event in events:
                        recorder.event(event.t, f"{event.kind} {event.goal or ''}: {event.detail}".strip(": "))
                        if event.kind in ("chosen", "yielded", "cleared", "held", "stopped"):
                            recorder.plan(event.t, coworker.planned_tool_path())
            t4 = clock()
            if recorder is not None:
                recorder.frame(t, cell, sample.head, sample.forward, sample.keypoints, estimate, state.truth,
                               sample.left_keypoints)
                recorder.action(t, action.label, action.ray)
                if left_action is not None:
                    recorder.action(t, left_action.label, left_action.ray, hand="left")
                if camera is not None and t >= next_image - 1e-9:
                    recorder.image(t, camera.render())
                    next_image = t + 1.0 / recorder.config.images_hz
            t5 = clock()
            if k + 1 < n:
                state = motion.state(step_at[k + 1] * dt)
                cell.pose_human(state)
            t6 = clock()
            if coworker is None:
                cell.step(step_at[k + 1] - step_at[k])
            else:
                coworker.drive(t, step_at[k + 1] - step_at[k], dt)
            t7 = clock()
            timing["sensors"] += t2 - t1
            timing["estimator"] += t3 - t2  # the goal estimate and the hand actions (HmdReader)
            timing["robot"] += t4 - t3
            timing["recording"] += t5 - t4
            timing["script"] += t6 - t5
            timing["physics"] += t7 - t6
            if pace is not None:
                ahead = (step_at[k + 1] * dt) / pace - (clock() - loop0)
                if ahead > 0:
                    time.sleep(ahead)
            if progress:
                _progress(k, n, loop0)
    except KeyboardInterrupt:
        status = "interrupted"
        raise
    except Exception as exc:
        status, error = "failed", f"{type(exc).__name__}: {exc}"
        raise
    finally:
        if recorder is not None:
            if status != "ok":
                recorder.event(cell.time, f"run {status}" + (f": {error}" if error else ""), "ERROR")
            recorder.close()
        if camera is not None:
            camera.close()
        wall = clock() - wall0
        timing["other"] = wall - sum(timing.values())
        summary = _summary(scenario, seed, estimator, motion, estimates, truth, cell, wall, dict(timing))
        summary.update(_action_summary(actions, action_truth, motion))
        if two_hands:
            summary.update({f"left_{k}": v for k, v in _action_summary(left_actions, left_truth, motion, "left").items()})
        summary["status"] = status
        summary["human"] = human
        if error:
            summary["error"] = error
        if rrd is not None:
            summary["recording"] = str(rrd)
        if surveyed is not None:
            summary["survey"] = surveyed.summary(layout)
        if coworker is not None and coworker.ticks:
            summary["robot"] = coworker.summary()
            summary["safety"] = coworker.safety_summary()
        result = RunResult(estimates, observations, truth, summary, coworker, actions, estimator.goals, left_actions)
        if out is not None:
            write_run(result, out)
    return result


def _summary(scenario, seed, estimator, motion, estimates, truth, cell, wall, timing) -> dict[str, Any]:
    times = [e.t for e in estimates]
    states = [e.state for e in estimates]
    sim_time = cell.time
    segments = state_segments(times, states)
    per_state: dict[str, float] = defaultdict(float)
    for seg in segments:
        per_state[seg.state] += seg.t_end - seg.t_start
    done = times[-1] if times else -1.0
    done_reaches = [r for r in motion.reaches if r.t_end <= done + 1e-9]
    reaches = score_reaches(times, states, done_reaches)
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
        "seed": seed,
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
    and per scripted pose change, the delay
    from the hand starting to form the pose to the first sample labelled with it (None if none is
    before the next change)."""
    segments = state_segments([a.t for a in actions], [a.label for a in actions])
    scored = [(a.label, g) for a, g in zip(actions, truth) if a.seen and g is not None and not a.flinch]
    times = np.array([a.t for a in actions])
    latency: dict[str, list[float | None]] = defaultdict(list)
    timeline = motion.right if hand == "right" else motion.left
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


def write_run(result: RunResult, out: str | Path) -> Path:
    """Write summary.json, estimates.csv (per-sample probabilities), trace.csv (what the HMD saw,
    replayable with ``hair estimate``), goals.json (the estimator's goal points), reaches.csv (the
    scripted reaches, so the folder is a session ``hair bench quality --sessions`` scores) and, with an
    arm, cue.wav (the goal hologram's spatial sound as the worker first heard it) into ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "summary.json", json.dumps(result.summary, indent=2) + "\n")
    write_estimates(out / "estimates.csv", result.estimates, result.actions or None, result.left_actions or None)
    write_trace(out / "trace.csv", result.observations)
    write_goals(out / "goals.json", result.goals)
    write_reaches(out / "reaches.csv", [LabelledReach(r["t_start"], r["t_end"], r["goal"])
                                        for r in result.summary.get("reaches", [])])
    if result.coworker is not None:
        cue = next((tk.cue for tk in result.coworker.ticks if tk.cue is not None), None)
        if cue is not None:
            write_cue_wav(out / "cue.wav", cue)  # the hologram's sound at the arm's first goal
    return out
