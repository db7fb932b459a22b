"""``hair run``'s core: a scenario's closed loop (:class:`hair.loop.ClosedLoop`) run headless to its end,
recorded to Rerun, and written as a run folder (summary, estimates, trace, goals, reaches).
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from hair.coworker import Coworker, CoworkerTick
from hair.errors import InvalidInputError
from hair.formats.arm_states import write_arm_states
from hair.formats.estimates import write_estimates
from hair.formats.outputs import atomic_write_text
from hair.formats.trace import LabelledReach, write_goals, write_reaches, write_trace
from hair.loop import ClosedLoop, LoopOptions, Sensed, Stages
from hair.progress import Progress
from hair.record import RecordConfig, Recorder
from hair.robot.cue import write_cue_wav
from hair.scenario import Scenario
from hair.sim.render import Camera
from hair.sim.survey import SurveyConfig
from hair.types import Action, Estimate, Goal, Observation

__all__ = ["RunResult", "record_sample", "record_tick", "run_scenario", "summary_schema", "write_run", "write_setup_failure"]


@dataclasses.dataclass
class RunResult:
    """What a run produced: per-sample estimates and observations, ground truth, and the summary."""

    estimates: list[Estimate]
    observations: list[Observation]
    truth: list[str | None]
    summary: dict[str, Any]  # summary.json: hair/schemas/summary.schema.json (summary_schema())
    coworker: Coworker | None = None
    actions: dict[str, list[Action]] = dataclasses.field(default_factory=dict)  # by hand: right, and left if tracked
    goals: tuple[Goal, ...] = ()  # the goal points the estimator used (detected ones after a survey)


def summary_schema() -> dict[str, Any]:
    """The JSON Schema of a run's ``summary.json`` (hair/schemas/summary.schema.json): every key a run
    writes, its type and meaning, for a reader of the results (a notebook, a dashboard) to rely on."""
    from importlib import resources

    return json.loads(resources.files("hair").joinpath("schemas/summary.schema.json").read_text())


def run_scenario(
    scenario: Scenario,
    *,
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
    """Run ``scenario`` headless (the :class:`hair.loop.ClosedLoop` of its options), recording it.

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
        survey: Survey the cell first (:mod:`hair.sim.survey`) and run on what the HMD perceived: detected
            goals for the estimator, the referenced base and detected goals for the arm. Default: the
            scenario's own ``survey`` (None: the true poses).
        human: How the worker moves, ``ideal`` or ``measured`` (:mod:`hair.human.model`); None: the
            scenario's own.
        safety: The safety layer's mode (``off``, ``stop``, ``scale``: :mod:`hair.robot.safety`); None:
            the scenario's own. Only for scenarios with an arm.

    An interruption (Ctrl-C) or a failure still writes the summary, marked ``interrupted`` or ``failed``
    with the error, and closes the recording with everything up to that moment; then it is re-raised.
    """
    if pace is not None and not (math.isfinite(pace) and pace > 0):
        raise InvalidInputError(f"pace must be a speed-up > 0, got {pace!r}")
    try:  # bad options: nothing written; an interruption while checking them (it may load the estimator) is said
        options = LoopOptions(seed, preset, dict(params or {}), human, safety, survey)
    except KeyboardInterrupt as exc:
        write_setup_failure(scenario, seed, out, exc)
        raise
    rrd = None
    if record is not False and record is not None:
        rrd = Path(record) if not isinstance(record, bool) else (None if out is None else Path(out) / "recording.rrd")
    status, error = "ok", None
    loop = recording = None
    try:  # from the loop's first line on, an interruption or failure still writes the summary (a signal can
        # land between any two statements: none may fall outside this)
        loop = _build(scenario, options, out, announce=progress and scenario.robot is not None)
        recording = _Recording(rrd, spawn, connect, record_config)
        recording.open(loop)
        _drive(loop, recording, pace, progress)
    except KeyboardInterrupt:
        status = "interrupted"
        raise
    except Exception as exc:
        status, error = "failed", f"{type(exc).__name__}: {exc}"
        raise
    finally:
        if loop is not None:  # else _build wrote what failed
            if recording is not None:
                recording.close(loop, status, error)
            summary = loop.finish(status, error)
            if rrd is not None:
                summary["recording"] = str(rrd)
            result = RunResult(loop.estimates, loop.observations, loop.truth, summary, loop.coworker,
                               loop.actions, loop.estimator.goals)
            if out is not None:
                write_run(result, out)
    return result


def _announce_compile() -> None:
    """Say so when the safety layer's and the worker model's kernels are not compiled yet (numba caches
    them beside their modules): the first run with an arm spends some 20 s compiling, in silence otherwise."""
    from hair.robot import safety

    cache = Path(safety.__file__).with_name("__pycache__")
    if not (any(cache.glob("safety._margins-*.nbi")) and any(cache.glob("worker._body-*.nbi"))):
        print("compiling the safety layer's kernels (numba, once, some 20 s; its real-time factor counts it)",
              file=sys.stderr, flush=True)


def _build(scenario: Scenario, options: LoopOptions, out: str | Path | None, announce: bool = False) -> ClosedLoop:
    """The scenario's loop; if building it fails (or is interrupted), ``out/summary.json`` says so."""
    try:
        if announce:
            _announce_compile()
        return ClosedLoop(scenario, options)
    except (Exception, KeyboardInterrupt) as exc:
        write_setup_failure(scenario, options.seed, out, exc)
        raise


def write_setup_failure(scenario: Scenario, seed: int, out: str | Path | None, exc: BaseException) -> None:
    """Say in ``out/summary.json`` what failed (or that it was interrupted) even when nothing ran."""
    if out is None:
        return
    Path(out).mkdir(parents=True, exist_ok=True)
    failed = ({"status": "interrupted", "error": "interrupted while setting up"}
              if isinstance(exc, KeyboardInterrupt) else {"status": "failed", "error": f"{type(exc).__name__}: {exc}"})
    failed.update({"scenario": scenario.name, "seed": seed})
    atomic_write_text(Path(out) / "summary.json", json.dumps(failed, indent=2) + "\n")


def _drive(loop: ClosedLoop, recording: _Recording, pace: float | None, progress: bool) -> None:
    """Run the loop to its end: sense, decide, record, advance each sample (at most ``pace`` x real time)."""
    clock = time.perf_counter
    loop0 = clock()  # --pace counts from the first sample
    bar = Progress(loop.n, "samples", show=progress)
    while not loop.done:
        sensed = loop.sense()
        robot = loop.decide()
        stages = Stages(loop.timing)
        recording.sample(loop, sensed, robot)
        stages.lap("recording")
        k = loop.k
        loop.advance()
        if pace is not None:
            ahead = loop.t / pace - (clock() - loop0)
            if ahead > 0:
                time.sleep(ahead)
        if k % 60 == 0 or k == loop.n - 1:
            bar.update(k + 1)


class _Recording:
    """A run's recording (a file, a spawned or connected viewer) and its HMD camera images, or nothing."""

    def __init__(self, rrd: Path | None, spawn: bool, connect: str | int | None, config: RecordConfig | None) -> None:
        self.rrd, self.spawn, self.connect, self.config = rrd, spawn, connect, config
        self.recorder: Recorder | None = None
        self.camera: Camera | None = None
        self.next_image = 0.0

    def open(self, loop: ClosedLoop) -> None:
        if self.rrd is None and not self.spawn and self.connect is None:
            return
        self.recorder = rec = Recorder(self.rrd, spawn=self.spawn, config=self.config, connect=self.connect)
        rec.scene(loop.cell, loop.estimator.labels, title=loop.scenario.name, safety=loop.coworker is not None)
        if rec.config.images_hz > 0:
            self.camera = Camera(loop.cell, "human/hmd", *rec.config.image_size)
        if loop.surveyed is not None:
            rec.survey(loop.surveyed)

    def sample(self, loop: ClosedLoop, sensed: Sensed, robot: CoworkerTick | None) -> None:
        rec = self.recorder
        if rec is None:
            return
        record_sample(rec, loop, sensed, robot)
        if self.camera is not None and sensed.t >= self.next_image - 1e-9:
            rec.image(sensed.t, self.camera.render())
            self.next_image = sensed.t + 1.0 / rec.config.images_hz

    def close(self, loop: ClosedLoop, status: str, error: str | None) -> None:
        if self.recorder is not None:
            if status != "ok":
                self.recorder.event(loop.cell.time, f"run {status}" + (f": {error}" if error else ""), "ERROR")
            self.recorder.close()
        if self.camera is not None:
            self.camera.close()


def record_sample(recorder: Recorder, loop: ClosedLoop, sensed: Sensed, robot: CoworkerTick | None) -> None:
    """One sample of a run into the recording (:func:`record_tick`)."""
    record_tick(recorder, loop.cell, loop.coworker, sensed.t, sensed.sample, sensed.estimate, sensed.actions,
                sensed.robot, robot, loop.state.truth)


def record_tick(recorder: Recorder, cell, coworker, t: float, sample, estimate, actions, observed,
                robot: CoworkerTick | None, truth: str | None) -> None:
    """One sample into the recording: the robot's tick (``observed``, a RobotTick: goal, hologram), the safety
    layer's, the events and the plan (``robot``), the worker, the estimate and the hand actions. ``hair run``
    and ``hair live --cell`` record through it."""
    if robot is not None:
        recorder.robot(t, observed.goal, observed.hologram)
        recorder.safety(t, robot.guard.separation, robot.guard.scale)
        for event in robot.events:
            recorder.event(event.t, f"{event.kind} {event.goal or ''}: {event.detail}".strip(": "))
        if robot.plan_changed:  # drawn only when recorded: 40 forward kinematics
            recorder.plan(t, coworker.planned_tool_path())
    recorder.frame(t, recorder.poses(cell), sample.head, sample.forward, sample.keypoints, estimate, truth)
    for hand, action in actions.items():
        recorder.action(t, action.label, action.ray, hand)


def write_run(result: RunResult, out: str | Path) -> Path:
    """Write summary.json, estimates.csv (per-sample probabilities), trace.csv (what the HMD saw,
    replayable with ``hair estimate``), goals.json (the estimator's goal points), reaches.csv (the
    scripted reaches, so the folder is a session ``hair bench quality --sessions`` scores) and, with an
    arm, arm.csv (its measured joint states per HMD sample: :mod:`hair.formats.arm_states`), arm_base.json (its
    base's pose, ``T_cell_base``, as ``hair live --robot-base`` reads it) and cue.wav (the goal hologram's
    spatial sound as the worker first heard it) into ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "summary.json", json.dumps(result.summary, indent=2) + "\n")
    write_estimates(out / "estimates.csv", result.estimates, result.actions)
    write_trace(out / "trace.csv", result.observations)
    write_goals(out / "goals.json", result.goals)
    write_reaches(out / "reaches.csv", [LabelledReach(r["t_start"], r["t_end"], r["goal"])
                                        for r in result.summary.get("reaches", [])])
    if result.coworker is not None:
        write_arm_states(out / "arm.csv", [(tk.t, tk.q, tk.dq) for tk in result.coworker.ticks])
        base = {"T_cell_base": np.round(result.coworker.T_world_base, 9).tolist()}  # hair live --robot-base
        atomic_write_text(out / "arm_base.json", json.dumps(base) + "\n")
        cue = next((tk.cue for tk in result.coworker.ticks if tk.cue is not None), None)
        if cue is not None:
            write_cue_wav(out / "cue.wav", cue)  # the hologram's sound at the arm's first goal
    return out
