"""A live headset session: one JSON HMD frame in, one JSON output frame out, whatever carries them.

The frame format is hair/schemas/hmd_frame.schema.json (validated on every frame); poses are turned into
the cell's frame once (:mod:`hair.human.headset`); the HMD sample goes through the same estimator and hand
action classifiers as a recorded trace (:class:`hair.estimation.reader.HmdReader`), and the answer
(hair/schemas/output_frame.schema.json) carries the estimate, each hand's action with its pointing ray,
and the goal pointed at. A frame that is not valid gets ``{"error": ...}`` naming the field, and the
session goes on. ``hair live`` carries it over WebSocket or Lab Streaming Layer (:mod:`hair.live.server`).
"""

from __future__ import annotations

import json
import time
from collections import deque
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from hair.errors import InvalidInputError
from hair.estimation import GoalEstimator
from hair.estimation.actions import pointed_goal
from hair.estimation.reader import HmdReader
from hair.human.hand import palm_point
from hair.human.headset import ANSWER_FRAMES, Headset, answer_to_headset, hand_joints
from hair.live import frame_json
from hair.types import Goal, Observation

__all__ = ["GAZES", "LiveSession", "frame_schema"]

MAX_FRAME_BYTES = 1 << 20
"""A frame larger than this [bytes] is answered with an error (a two-hand frame is some 3 kB); the WebSocket
server reads messages up to 4 MiB and closes a connection with code 1009 past that (docs/live.md)."""
MAX_AHEAD_S = 30.0
"""A frame's ``t`` may run at most this far [s] ahead of the session's clock (the last frame's ``t`` plus the
time since it arrived): a time far off is refused and the clock stays where it was."""


def _short(error) -> str:
    """A schema error's message without the offending value where that is long (a joint array)."""
    if error.validator in ("minItems", "maxItems") and isinstance(error.instance, list):
        bound = "at least" if error.validator == "minItems" else "at most"
        return f"{len(error.instance)} items, expected {bound} {error.validator_value}"
    message = error.message
    return message if len(message) <= 200 else message[:160] + f"... ({len(message)} characters)"


GAZES = ("head", "eyes")
KEPT_TIMES = 100_000
"""How many frames' processing times a session keeps (some 18 minutes at 90 Hz) for its report."""


class _Times(deque):
    """The last frames' processing times [s], and how many were timed in all (``timed``)."""

    def __init__(self, maxlen: int) -> None:
        super().__init__(maxlen=maxlen)
        self.timed = 0

    def append(self, x: float) -> None:
        super().append(x)
        self.timed += 1


@cache
def frame_schema() -> dict[str, Any]:
    """The HMD frame's JSON Schema (hair/schemas/hmd_frame.schema.json)."""
    return json.loads(resources.files("hair").joinpath("schemas/hmd_frame.schema.json").read_text())


def _validator():
    import jsonschema

    return jsonschema.Draft202012Validator(frame_schema())


_FAST: list = []
_NUMBER = (int, float)  # what json.loads gives for a JSON number (bool is neither type)
_SIDES = frozenset(("right", "left"))


def _hands_plainly_valid(hands: Any) -> bool:
    """Whether ``hands`` is what the schema's ``hands`` allows, checked by a plain loop: an object of at
    most ``right`` and ``left``, each null or ``{"joints": [21 to 26 points of three numbers]}``. Never
    true of hands the schema refuses (it may be false of some it takes: the whole schema then decides)."""
    if type(hands) is not dict or not _SIDES.issuperset(hands):
        return False
    for hand in hands.values():
        if hand is None:
            continue
        if type(hand) is not dict or len(hand) != 1 or type(joints := hand.get("joints")) is not list \
                or not 21 <= len(joints) <= 26:
            return False
        for p in joints:
            if type(p) is not list or len(p) != 3 or type(p[0]) not in _NUMBER or type(p[1]) not in _NUMBER \
                    or type(p[2]) not in _NUMBER:
                return False
    return True


def _fast_check():
    """The frame schema compiled to Python (fastjsonschema), the hands' joints checked by a plain loop
    where they are plainly valid (fastjsonschema formats a name for every point it checks: a fifth of a
    two-hand frame's work) and the rest of the frame by the compiled schema; hands that are not plainly
    valid go to the whole compiled schema, so the verdict is always the schema's own. A valid two-hand frame
    passes in some 15 us; jsonschema (0.8 ms for 21 joints) names what is wrong with an invalid one."""
    if not _FAST:
        import fastjsonschema

        whole = fastjsonschema.compile(frame_schema())

        def check(frame: Any) -> None:
            if type(frame) is dict and "hands" in frame and _hands_plainly_valid(frame["hands"]):
                whole({k: v for k, v in frame.items() if k != "hands"})  # hands are optional: the rest alone
            else:
                whole(frame)

        _FAST.append(check)
    return _FAST[0]


class LiveSession:
    """The estimator and hand actions of one headset, fed frame by frame.

    Args:
        goals: The goals, in the cell's frame.
        preset, params: The estimator's preset and parameters.
        frame: The headset's convention when a frame does not say (``openxr``, ``unity``, ``cell``).
        T_cell_from_headset: The calibration (4x4) from the headset's space, turned z up, to the cell.
        gaze: ``head`` (the HMD's forward axis, as the paper) or ``eyes`` (the frames' eye-gaze ray; a
            frame without one, a blink, has no gaze). Both are recorded.
        hands: The hands tracked (``right``, and ``left`` for both).
        robot: The live cell's arm whose intent each answer carries: :class:`hair.live.intent.RobotIntent`
            (planned only) or :class:`hair.live.cell.LiveCell` (the workcell stepped with the stream, the
            safety layer on); None: ``robot`` is null.
        connect, spawn: With a live cell (``robot`` a :class:`hair.live.cell.LiveCell`): also stream its
            recording to a running Rerun viewer or server at this gRPC URL or port, or to a spawned viewer,
            as ``hair run --connect`` and ``--spawn`` do.
        record: A folder: :meth:`close` writes the session there as a trace (``trace.csv``, the cell's
            frame, with the hand joints) and its ``goals.json``, which ``hair estimate`` replays; the
            Rerun recording ``recording.rrd`` (what the HMD saw, the estimate, the hand actions) is
            written as the frames come, every 30 frames (:class:`hair.record.LiveTraceRecorder`).
        answer: Where the answers' positions are given: ``cell`` (the cell's frame) or ``headset`` (each
            frame's own convention and space, through the calibration's inverse: what a headset app
            renders directly; the answer then says ``"frame"``).
        arm_feed: A robot bridge's measured arm states on a connection of their own
            (:class:`hair.live.arm_feed.ArmFeed`): a frame without ``arm`` is guarded from its latest (the
            robot must guard a real arm), and each answer's ``robot`` goes back to the bridge.
    """

    def __init__(self, goals: list[Goal], preset: str = "hair", params: dict | None = None, *, frame: str = "openxr",
                 T_cell_from_headset: np.ndarray | None = None, gaze: str = "head",
                 hands: tuple[str, ...] = ("right",), robot=None, record: str | None = None,
                 connect: str | int | None = None, spawn: bool = False, answer: str = "cell", arm_feed=None,
                 estimator=None) -> None:
        if gaze not in GAZES:
            raise InvalidInputError(f"gaze must be one of {list(GAZES)}, got {gaze!r}")
        if answer not in ANSWER_FRAMES:
            raise InvalidInputError(f"answer must be one of {list(ANSWER_FRAMES)}, got {answer!r}")
        self.answer = answer
        if arm_feed is not None and not getattr(robot, "reads_arm", False):
            raise InvalidInputError("an arm feed needs a robot that guards a real arm (--robot B --safety MODE)")
        self.arm_feed = arm_feed
        self.headsets = {f: Headset(f, T_cell_from_headset) for f in ("openxr", "unity", "cell")}
        Headset(frame)  # checks the name
        self.frame, self.gaze, self.hands = frame, gaze, hands
        # ``estimator``: one made by the caller (an adapting one, hair.bench.adapt), else the preset's
        self.reader = HmdReader(estimator or GoalEstimator(goals, preset, **(params or {})), "left" in hands, hands)
        # warm(): the estimator and calibration a shadow session is made with, the last frame, and the
        # shadow it is run through (made at the first warm)
        self._estimator_args = (preset, params, T_cell_from_headset)
        self._last_frame: str | bytes | dict | None = None
        self._shadow: LiveSession | None = None
        self.goal_points = {g.id: np.asarray(g.position, float) for g in goals}
        self._told_goals = False
        self._validate = _validator()
        self._fast = _fast_check()
        self._last_t: float | None = None
        self._last_wall = 0.0  # time.monotonic() when the last frame was accepted
        self._arm: dict | None = None  # the last frame's measured arm state (robot.reads_arm)
        self.robot = robot
        self.record = record
        self.goals = list(goals)
        self.observations: list[Observation] = []
        # per frame, received to answer sent (the transports time it): the last KEPT_TIMES, so a session of
        # hours keeps a bounded memory; ``timed`` counts them all
        self.processing_s: deque[float] = _Times(maxlen=KEPT_TIMES)
        self._rrd = None  # the session's Rerun recording, opened at its first valid frame
        # --cell: its workcell recorded, streamed to a viewer, or both, as hair run does
        self._cell_records = record is not None and hasattr(robot, "record")
        if hasattr(robot, "record") and (record is not None or connect is not None or spawn):
            name = Path(record).name if record is not None else "streamed"
            robot.record(None if record is None else Path(record) / "recording.rrd", self.reader.labels,
                         title=f"hair live --cell ({name})", connect=connect, spawn=spawn)

    def handle(self, text: str | bytes | dict) -> dict[str, Any]:
        """One frame (JSON text, or its object already parsed) in; its output frame out, or ``{"error":
        ...}`` for a bad one."""
        self._last_frame = text
        try:
            obs, head, head_rot = self.observation(text)
        except InvalidInputError as exc:
            return {"error": str(exc)}
        reading = self.reader.update(obs.with_eyes() if self.gaze == "eyes" else obs, head=head)
        if self.record is not None:
            self.observations.append(obs)
            if not self._cell_records:
                self._recorder().add(obs, reading.estimate, reading.actions)
        e = reading.estimate
        actions = {h: {"label": a.label, "ray": None if a.ray is None else np.round(a.ray, 5).tolist()}
                   for h, a in reading.actions.items()}
        pointed = next((pointed_goal(a.ray, self.goal_points) for a in reading.actions.values() if a.ray is not None), None)
        if self.robot is None:
            robot = None
        elif getattr(self.robot, "reads_arm", False):
            robot = self.robot.tick(e, reading.actions, obs, head_rot, arm=self._arm)
            if self.arm_feed is not None:
                self.arm_feed.tell(robot, e.t, self.robot.schedule)
        else:
            robot = self.robot.tick(e, reading.actions, obs, head_rot)
        out = {"t": e.t, "state": e.state, "probs": dict(zip(self.reader.labels, np.round(e.probs, 6).tolist())),
               "actions": actions, "pointed": pointed, "robot": robot}
        if not self._told_goals:  # the session's first answer: the goal points, for the headset to show
            out["goals"] = {g: np.round(p, 5).tolist() for g, p in self.goal_points.items()}
            self._told_goals = True
        return out if self.answer == "cell" else answer_to_headset(out, self._headset)

    def warm(self) -> None:
        """Run the last frame through a shadow session (same goals, estimator and conventions; no robot, no
        recording), and forget it, so that the next frame finds this code and its data in the caches.

        A server calls it just before the next frame is due (:class:`hair.live.server.Pace`). Between a
        headset's frames (11 ms at 90 Hz) the CPU runs other work, and a frame met cold takes some 3x as
        long as one met warm on the 2-core machine of docs/live.md (1.4 against 0.5 ms); the session's own
        state is untouched, so its answers are the same with or without."""
        frame, self._last_frame = self._last_frame, None
        if frame is None:
            return
        if self._shadow is None:
            preset, params, T = self._estimator_args
            self._shadow = LiveSession(self.goals, preset, params, frame=self.frame, T_cell_from_headset=T,
                                       gaze=self.gaze, hands=self.hands, answer=self.answer)
        frame_json.dumps(self._shadow.handle(frame))  # the answer's encoding warmed too

    def _checked(self, text: str | bytes | dict) -> dict:
        """The frame parsed and validated against hmd_frame.schema.json, or InvalidInputError naming the
        field: a frame too large or nested too deep is refused in one line, as any other bad frame."""
        if not isinstance(text, dict) and len(text) > MAX_FRAME_BYTES:
            raise InvalidInputError(f"frame: {len(text)} bytes, more than the {MAX_FRAME_BYTES} a frame may have")
        try:
            frame = text if isinstance(text, dict) else frame_json.loads(text)
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise InvalidInputError(f"not a JSON frame: {exc}") from None
        except RecursionError:
            raise InvalidInputError("not a JSON frame: nested too deep (a frame nests four levels)") from None
        try:
            self._fast(frame)
            error = None
        except RecursionError:
            raise InvalidInputError("frame: nested too deep (a frame nests four levels)") from None
        except Exception:  # noqa: BLE001 - fastjsonschema's own exception: jsonschema says what and where
            error = next(iter(sorted(self._validate.iter_errors(frame), key=lambda e: list(e.absolute_path))), None)
        if error is not None:
            where = "/".join(str(p) for p in error.absolute_path) or "frame"
            raise InvalidInputError(f"{where}: {_short(error)}")
        return frame

    def observation(self, text: str | bytes | dict) -> tuple[Observation, np.ndarray, np.ndarray]:
        """The frame as an Observation in the cell's frame, the HMD position (for the hand actions) and its
        rotation (columns forward, left, up; for a live cell's worker)."""
        frame = self._checked(text)
        t = float(frame["t"])
        if not np.isfinite(t) or (self._last_t is not None and t < self._last_t):
            raise InvalidInputError(f"t: the sample's time must be finite and not go back, got {t} after {self._last_t}")
        now = time.monotonic()
        if self._last_t is not None and (t - self._last_t) - (now - self._last_wall) > MAX_AHEAD_S:
            raise InvalidInputError(f"t: {t} is {t - self._last_t:.3f} s after the last frame's {self._last_t}, but "
                                    f"only {now - self._last_wall:.3f} s passed here; a frame may run at most "
                                    f"{MAX_AHEAD_S:g} s ahead of the session's clock (refused; the clock stays)")
        headset = self._headset = self.headsets[frame.get("frame", self.frame)]
        head = headset.point(frame["head"]["position"])
        rot = headset.rotation(frame["head"]["orientation"])
        eyes = frame.get("eye_gaze")
        eye = (None, None) if eyes is None else (headset.point(eyes["origin"]), headset.direction(eyes["direction"]))
        joints = {}
        for side in ("right", "left"):
            hand = (frame.get("hands") or {}).get(side)
            joints[side] = None if hand is None else headset.points(hand_joints(hand["joints"], f"hands/{side}/joints"))
        self._arm = self._arm_state(frame.get("arm"))
        if self._arm is None and self.arm_feed is not None:
            self._arm = self.arm_feed.latest()  # the robot bridge's, if fresh
        self._last_t, self._last_wall = t, now
        palm = {s: None if j is None else palm_point(j) for s, j in joints.items()}
        obs = Observation(t, palm["right"], head, rot[:, 0], joints["right"], palm["left"] if "left" in self.hands else None,
                          joints["left"] if "left" in self.hands else None, *eye)
        return obs, head, rot


    def _arm_state(self, arm: dict | None) -> dict | None:
        """The frame's measured arm state, if the session's robot guards a real arm from it (else refused:
        a sender must not believe an arm is guarded that is not)."""
        if arm is None:
            return None
        if not getattr(self.robot, "reads_arm", False):
            raise InvalidInputError("arm: this server guards no real arm (serve with --robot B --safety MODE, or "
                                    "--cell NAME --arm measured, to guard it from the frames' measured arm state)")
        for name in ("q", "dq"):
            if not np.all(np.isfinite(np.asarray(arm[name], float))):
                raise InvalidInputError(f"arm/{name}: the arm's measured joint state must be finite, got {arm[name]}")
        return arm

    def _recorder(self):
        if self._rrd is None:
            from hair.record import LiveTraceRecorder

            Path(self.record).mkdir(parents=True, exist_ok=True)
            self._rrd = LiveTraceRecorder(Path(self.record) / "recording.rrd", self.goals, self.reader.labels,
                                          title="hair live session")
        return self._rrd

    def processing(self) -> str:
        """The frames answered and their processing time, received to answer sent: median, p99, max."""
        if not self.processing_s:
            return "no frames answered"
        ms = np.array(self.processing_s) * 1e3
        kept = "" if ms.size == self.processing_s.timed else f" (of the last {ms.size})"
        return (f"{self.processing_s.timed} frames; received to answer sent{kept} {np.median(ms):.2f} ms median, "
                f"{np.percentile(ms, 99):.2f} ms p99, {ms.max():.2f} ms max")

    def close(self) -> str | None:
        """The session's end: with ``record``, its trace and goals written there (returns the folder)."""
        if hasattr(self.robot, "close"):
            self.robot.close()
        if self.record is None or not self.observations:
            return None
        if self._rrd is not None:
            self._rrd.close()
            self._rrd = None
        from hair.formats.trace import write_goals, write_trace

        folder = Path(self.record)
        folder.mkdir(parents=True, exist_ok=True)
        write_trace(folder / "trace.csv", self.observations)
        write_goals(folder / "goals.json", self.goals)
        return str(folder)
