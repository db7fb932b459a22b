"""The workcell as the twin of a real cell, run from a live headset (``hair live --cell LAYOUT``).

Where :class:`hair.live.intent.RobotIntent` only plans, a :class:`LiveCell` runs the MuJoCo workcell in
step with the stream: each frame poses the simulated worker where the headset says the head and hands
are (:func:`worker_state`), steps the physics to the frame's time with the arm driven by the supervisor
and the safety layer, as ``hair run`` does (:class:`hair.coworker.Coworker`), and answers with the arm's
joint state, its intent (goal, hologram, ghost trajectory) and the safety layer's verdict. A gap between
frames longer than ``max_gap_s`` is stepped as ``max_gap_s`` (a stalled stream does not make the
physics catch up in one frame).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from hair.coworker import Coworker
from hair.human.hand import HAND_POSES, hand_pose
from hair.human.headset import level_frame
from hair.robot.guarding import MeasuredArm, safety_word
from hair.robot.planning import JointState
from hair.robot.supervisor import RobotConfig
from hair.runner import record_tick
from hair.sim.layout import load_layout
from hair.sim.motion import HEAD_OFFSET, MIRROR, REST_HAND, HumanState, yaw_matrix
from hair.sim.sensors import SensorSample
from hair.sim.workcell import Workcell
from hair.types import HMD_RATE_HZ, Action, Estimate, Goal, Observation

__all__ = ["LiveCell", "rest_frame", "worker_state"]


def _hand_frame(joints: np.ndarray | None, side: str, fallback: np.ndarray) -> np.ndarray:
    """The hand's frame from its joints: forward from the wrist to the middle finger's base, left across
    the knuckles (index to little finger's base for the right hand, mirrored for the left)."""
    if joints is None or not np.all(np.isfinite(joints[[0, 5, 9, 17]])):
        return fallback
    x = joints[9] - joints[0]
    across = joints[5] - joints[17] if side == "right" else joints[17] - joints[5]
    if np.linalg.norm(x) < 1e-6:
        return fallback
    x = x / np.linalg.norm(x)
    y = across - (across @ x) * x
    if np.linalg.norm(y) < 1e-6:
        return fallback
    y = y / np.linalg.norm(y)
    return np.column_stack([x, y, np.cross(x, y)])


def worker_state(obs: Observation, actions: Mapping[str, Action], last: HumanState | None = None,
                 head_rot: np.ndarray | None = None) -> HumanState:
    """The simulated worker posed from one headset frame: the head as the frame turns it (``head_rot``,
    else level about the gaze), the body under it, turned to its heading, each hand at its tracked palm
    with the pose its action names (``open`` for none); a hand that is not tracked stays where it was
    last seen (or at rest), marked untracked."""
    if head_rot is None:
        head_rot = level_frame(obs.gaze if obs.gaze is not None else np.array([1.0, 0.0, 0.0]))
    yaw = math.atan2(head_rot[1, 0], head_rot[0, 0])
    head = np.asarray(obs.head if obs.head is not None else (last.head_pos if last else HEAD_OFFSET), float)
    body = head - yaw_matrix(yaw) @ HEAD_OFFSET
    hands = {}
    for side, mirror in (("right", np.ones(3)), ("left", MIRROR)):
        point, joints = obs.point(side), obs.joints(side)
        prev = None if last is None else (last.hand_pos if side == "right" else last.left_pos)
        prev_rot = None if last is None else (last.hand_rot if side == "right" else last.left_rot)
        at_rest = body + yaw_matrix(yaw) @ (REST_HAND * mirror)
        pos = np.asarray(point, float) if point is not None else (prev if prev is not None else at_rest)
        rot = _hand_frame(joints, side, prev_rot if prev_rot is not None else yaw_matrix(yaw))
        action = actions.get(side)
        label = action.label if action is not None and action.label in HAND_POSES else "open"
        hands[side] = (pos, rot, hand_pose(label), point is not None)
    (rp, rr, rpose, rseen), (lp, lr, lpose, lseen) = hands["right"], hands["left"]
    return HumanState(obs.t, body, yaw, head, head_rot, rp, rr, rpose, rseen, None, lp, lr, lpose, lseen)


def rest_frame() -> str:
    """A frame of a worker standing at rest (the cell's frame, JSON): a session's first tick on it loads
    the safety layer's and the worker model's compiled kernels, some seconds once per process, so that
    ``hair live --cell`` warms them on a probe session before it listens."""
    from hair.live.send import frame_of

    hand = REST_HAND + (0.0, 0.0, 0.0)
    joints = hand + np.linspace(0.0, 0.1, 21)[:, None] * (1.0, 0.0, 0.0)
    return json.dumps(frame_of(Observation(0.0, hand, HEAD_OFFSET.copy(), np.array([1.0, 0.0, 0.0]), joints)))


class LiveCell:
    """The workcell stepped in time with a live headset; a :class:`hair.live.session.LiveSession`'s robot.

    Args:
        layout: The cell's layout (its goals are the estimator's).
        config: The arm's behaviour and safety (:class:`RobotConfig`; default ``yield`` with the layer in
            ``scale``).
        seed: The supervisor's random goal order.
        physics_dt: The physics step [s].
        rate_hz: The headset's frame rate (the safety layer's period).
        hands: The hands the headset tracks (``right``, and ``left`` for both): the safety layer guards
            each, and holds a protective stop while a guarded hand is not seen, as it does for a lost one.
        max_gap_s: The longest gap between frames stepped as it is [s].
        preview_s, samples: How far ahead the ghost's trajectory is reported, at how many instants.
        keep_s: How much of the coworker's per-frame history is kept [s] (:meth:`Coworker.forget`): a
            session of hours keeps a bounded memory.
        real_arm: The twin of a real arm: each frame carries its measured joint state (``arm``), which the
            simulated arm mirrors (its servos' target) and the safety layer guards
            (:func:`hair.robot.guarding.guard_turn`); a frame without it holds a protective stop. False:
            the simulated arm follows the plan.
    """

    def __init__(self, layout: str, config: RobotConfig | None = None, seed: int = 0, physics_dt: float = 0.001,
                 rate_hz: float = HMD_RATE_HZ, hands: tuple[str, ...] = ("right",), max_gap_s: float = 0.1,
                 preview_s: float = 1.0, samples: int = 6, keep_s: float = 10.0, real_arm: bool = False) -> None:
        self.layout = load_layout(layout)
        self.config = config or RobotConfig(behaviour="yield")
        self.cell = Workcell(self.layout, physics_dt, ghost=True, left_hand="left" in hands)
        self.coworker = Coworker(self.cell, self.config, np.random.default_rng(seed), rate_hz=rate_hz)
        self.dt, self.rate_hz, self.max_gap_s = physics_dt, rate_hz, max_gap_s
        self.preview = np.linspace(0.0, preview_s, samples)
        self.keep = max(1, round(keep_s * rate_hz))
        self.state: HumanState | None = None
        self.recorder = None  # :meth:`record`
        self.t: float | None = None  # the physics' time on the stream's clock
        self.real_arm = MeasuredArm(self.coworker.safety) if real_arm else None

    def record(self, path, labels, title: str = "hair live --cell", connect: str | int | None = None,
               spawn: bool = False) -> None:
        """Record the session as ``hair run`` records a run (the workcell in 3D with the ghost and the
        hologram, the estimate, the hand actions, the safety layer) to the ``.rrd`` ``path`` (None: none),
        and stream it to a running viewer or server (``connect``, a gRPC URL or port) or a spawned one."""
        from hair.record import Recorder

        self.recorder = Recorder(path, spawn=spawn, connect=connect)
        self.recorder.scene(self.cell, tuple(labels), title=title, safety=True)

    def close(self) -> None:
        """Finish the recording, if any."""
        if self.recorder is not None:
            self.recorder.close()
            self.recorder = None

    @property
    def reads_arm(self) -> bool:
        """Whether the session passes each frame's measured arm state (the twin of a real arm)."""
        return self.real_arm is not None

    @property
    def goals(self) -> list[Goal]:
        return list(self.layout.goals)

    @property
    def schedule(self):
        """The arm's plan (:class:`hair.robot.schedule.ArmSchedule`), which a real arm's controller follows."""
        return self.coworker.schedule

    def tick(self, estimate: Estimate, actions: Mapping[str, Action], obs: Observation,
             head_rot: np.ndarray | None = None, arm: Mapping | None = None) -> dict[str, Any]:
        """One frame in: the worker posed, the physics stepped to its time (the arm following the plan, or
        with ``real_arm`` the frame's measured ``arm`` state), the robot's turn; the arm's state, intent
        and safety verdict out."""
        t = estimate.t
        self.state = worker_state(obs, actions, self.state, head_rot)
        self.cell.pose_human(self.state, forward=self.t is None)
        measured = None if self.real_arm is None else self.real_arm.read(self.coworker.supervisor, t, arm)
        if self.t is not None and t > self.t:
            steps = max(1, round(min(t - self.t, self.max_gap_s) / self.dt))
            if self.real_arm is not None:  # the simulated arm mirrors the real one (held where last seen while unseen)
                held = self.real_arm.state or JointState.at_rest(self.cell.arm_state()[0])
                self.cell.command_arm(held.q, held.dq if arm is not None else np.zeros(6))
                self.cell.step(steps)
            else:
                self.coworker.drive(self.t, steps, self.dt)
        self.t = t
        s = self.state
        palms = {"right": s.hand_pos, "left": s.left_pos}
        robot = self.coworker.observe(t, s.head_pos, s.head_rot, palms)
        joints = {side: obs.joints(side) for side in (("right", "left") if self.cell.left_hand else ("right",))}
        sample = SensorSample(t, s.head_pos, s.head_rot[:, 0], joints, obs)
        tick = self.coworker.act(t, estimate, dict(actions), sample, t + 1.0 / self.rate_hz, measured=measured)
        if self.recorder is not None:
            record_tick(self.recorder, self.cell, self.coworker, t, sample, estimate, actions, robot, tick, None)
        if len(self.coworker.ticks) > 2 * self.keep:
            self.coworker.forget(self.keep)
        sup, guard = self.coworker.supervisor, tick.guard
        seen = None if self.real_arm is None else ("measured" if arm is not None else "missing")
        plan = [self.coworker.schedule.state(t + dt).q for dt in self.preview]
        return {
            "behaviour": self.config.behaviour, "mode": sup.mode, "stopped": sup.stopped, "goal": robot.goal,
            "hologram": None if robot.hologram is None else np.round(robot.hologram, 4).tolist(),
            "ghost": {"t": np.round(t + self.preview, 4).tolist(), "q": np.round(plan, 4).tolist(),
                      "tool": [np.round(self.coworker.kinematics.tool_pose(q).translation, 4).tolist() for q in plan]},
            "arm": {"q": np.round(robot.q, 4).tolist(), "tool": np.round(robot.tool, 4).tolist()},
            "safety": {**safety_word(self.coworker.safety, guard, guard.stopped or seen == "missing", seen),
                       "hand_distance_m": round(float(robot.hand_distance), 4)},
            "events": [[e.t, e.kind, e.goal] for e in tick.events],
        }
