"""The scenario API for the scripted worker; it compiles to a :class:`~hair.sim.motion.Motion`.

A :class:`Script` is written like a stage direction, one action after another on a running clock::

    s = Script(layout)
    s.hold(0.5)
    s.reach("cylinder", duration=1.2)   # the gaze turns to the cylinder `gaze_lead` s earlier
    s.hold(0.6)
    s.turn_body(2 * math.pi, duration=4.0)
    motion = s.build()
    motion.state(t)                      # the worker at time t: HumanState

The hand and the gaze are scripted in the body frame, so turning the body carries both (as a person
turning on the spot does). Every action also keeps the ground truth: the goal the worker is heading
for, or None while turning away or reaching for a point that is no goal.
"""

from __future__ import annotations

import math

import numpy as np

from hair.errors import InvalidInputError
from hair.human.hand import HandPose, hand_pose
from hair.human.model import IDEAL, POINT_SIGMA_DEG, HumanModel, resolve_human, sample
from hair.sim.aiming import palm_for_tip, scattered
from hair.sim.frames import yaw_pitch_matrix
from hair.sim.layout import Layout
from hair.sim.motion import (
    HANDS,
    HEAD_OFFSET,
    MIRROR,
    REST_HAND,
    HandMotion,
    HumanState,
    Motion,
    Reach,
    yaw_matrix,
)
from hair.sim.trajectory import Track

__all__ = ["HANDS", "HEAD_OFFSET", "REST_HAND", "HandMotion", "HumanState", "Motion", "Reach", "Script"]


class _HandScript:
    """One hand's timeline while a script is written."""

    def __init__(self, rest: np.ndarray) -> None:
        self.rest = rest
        self.track = Track(rest)
        self.pose_name = "open"
        self.poses: list[tuple[float, float, HandPose, HandPose]] = []
        self.pose_names: list[str] = []
        self.lost: list[tuple[float, float]] = []
        self.pointed: tuple[np.ndarray, float, float, float] | None = None  # last point_at: target, distance, scatter, miss


class Script:
    """Builder of a scripted worker on a running clock (:attr:`now` [s]).

    ``lean`` moves the torso and head. The hand actions (``reach``, ``point_at``, ``lift``, ``visit``,
    ``retract``, ``hand_pose``, ``lose_tracking``) move the right hand, or the left with ``hand="left"``; a script that uses the left
    hand gives the worker one (its rest mirrors the right's).

    Args:
        layout: The goal objects; reach and look targets may be their names.
        gaze_lead: How long before the hand sets off the gaze turns to a reach's target [s].
        gaze_shift: Duration of a gaze shift (eyes and head) [s].
        body_pos: Where the worker stands, on the floor [m].
        human: How the worker reaches (:mod:`hair.human.model`): ``ideal`` (the default: the palm ends on
            the grasp point, the head turns to point at it ``gaze_lead`` before the hand sets off) or
            ``measured`` (the palm comes to rest off the grasp point, the head ends up pointing off the
            goal and turns towards it only in some reaches, when it does ``head_lead_s`` before the hand
            arrives; in the others it points there as the hand sets off), drawn from ``rng``.
        rng: The measured worker's draws (default: seed 0).
    """

    def __init__(self, layout: Layout, gaze_lead: float = 0.3, gaze_shift: float = 0.25,
                 body_pos=(0.0, 0.0, 0.0), human: HumanModel | str = IDEAL,
                 rng: np.random.Generator | None = None) -> None:
        for name, value in (("gaze_lead", gaze_lead), ("gaze_shift", gaze_shift)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise InvalidInputError(f"{name} must be a finite duration >= 0 s, got {value!r}")
        self.layout = layout
        self.human = resolve_human(human)
        self._rng = rng if rng is not None else np.random.default_rng(0)
        self.gaze_lead, self.gaze_shift = float(gaze_lead), max(float(gaze_shift), 1e-3)
        self.now = 0.0
        self._body_pos = np.asarray(body_pos, float)
        self._yaw = Track(np.zeros(1))
        self._hands = {"right": _HandScript(REST_HAND)}
        start_look = np.array([1.2, 0.0, 1.1]) - HEAD_OFFSET  # straight across the table, at no goal
        self._gaze = Track(start_look / np.linalg.norm(start_look), normalise=True)
        self._truth: list[tuple[float, str | None]] = [(0.0, None)]
        self._reaches: list[Reach] = []
        self._lean: Track | None = None

    # -- helpers ---------------------------------------------------------------------------------
    def _hand(self, hand: str) -> _HandScript:
        """The timeline of ``hand`` ("right" or "left"; the left's begins on its first use)."""
        if hand not in HANDS:
            raise InvalidInputError(f"hand must be one of {list(HANDS)}, got {hand!r}")
        if hand not in self._hands:
            self._hands[hand] = _HandScript(REST_HAND * MIRROR)
        return self._hands[hand]

    @staticmethod
    def _duration(value: float, name: str = "duration") -> float:
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise InvalidInputError(f"{name} must be a finite duration > 0 s, got {value!r}")
        return float(value)

    def _to_body(self, world) -> np.ndarray:
        yaw = float(self._yaw.final()[0])
        return yaw_matrix(yaw).T @ (np.asarray(world, float) - self._body_pos)

    def _target(self, target) -> tuple[np.ndarray, str | None]:
        """A world point for a goal name (its grasp point) or an explicit point."""
        if isinstance(target, str):
            return np.asarray(self.layout.object(target).grasp_point, float), target
        try:
            from hair.types import as_vector3

            return np.array(as_vector3(target, "reach target")), None
        except InvalidInputError:
            raise InvalidInputError(f"a target must be a goal name or a 3-D point, got {target!r}") from None

    def _set_truth(self, t: float, goal: str | None) -> None:
        if self._truth[-1][1] != goal:
            self._truth.append((t, goal))

    def _look(self, t0: float, world_point) -> None:
        head_b = HEAD_OFFSET
        direction = self._to_body(world_point) - head_b
        t0 = max(t0, self._gaze.end_time)
        self._gaze.move(t0, t0 + self.gaze_shift, direction / np.linalg.norm(direction))

    def _look_as_measured(self, end: np.ndarray, arrival: float) -> None:
        """The measured worker's head for a reach to ``end`` arriving at ``arrival``: it ends up pointing
        ``head_arrival_deg`` off the target; in ``head_turned_share`` of the reaches it turns there, half
        way ``head_lead_s`` before the hand arrives, in the others it is already pointing there (it turns
        as the hand sets off)."""
        m = self.human
        head_world = self._body_pos + yaw_matrix(float(self._yaw.final()[0])) @ HEAD_OFFSET
        aim = m.head_aim(end - head_world, self._rng)
        point = head_world + aim * float(np.linalg.norm(end - head_world))
        if self._rng.random() < m.head_turned_share and m.head_lead_s is not None:
            t0 = arrival - sample(m.head_lead_s, self._rng, 0.0) - self.gaze_shift / 2
        else:  # already pointing there as the hand sets off
            t0 = self.now - self.gaze_shift
        self._look(t0, point)

    # -- actions ---------------------------------------------------------------------------------
    def hold(self, duration: float) -> Script:
        """Stay still."""
        self.now += self._duration(duration)
        return self

    def reach(self, target, duration: float = 1.2, via=None, lift: float = 0.0, pose: str = "pre_grasp",
              look: bool = True, hand: str = "right") -> Script:
        """Move the palm onto a goal (by name: its grasp point) or to a point, on a minimum-jerk path.

        The path curves through ``via`` (a goal name or point) if given, or, with ``lift`` > 0 [m],
        through the point ``lift`` above the middle of the move (lifting over the table, as a hand moving
        between objects does). The hand shapes ``pose`` on the way; the gaze leads by ``gaze_lead``."""
        duration = self._duration(duration)
        end, goal = self._target(target)
        if not (math.isfinite(lift) and lift >= 0):
            raise InvalidInputError(f"lift must be a finite height >= 0 m, got {lift!r}")
        h = self._hand(hand)
        via_b = None
        if via is not None:
            via_b = self._to_body(self._target(via)[0])
        elif lift > 0:
            via_b = 0.5 * (h.track.final() + self._to_body(end)) + np.array([0.0, 0.0, lift])
        if self.human.ideal:
            if look:
                self._look(self.now - self.gaze_lead, end)
        else:
            if look:
                self._look_as_measured(end, self.now + duration)
            end = end + self.human.rest_offset(self._rng)
        h.track.move(self.now, self.now + duration, self._to_body(end), via_b)
        self._shape(pose, self.now, self.now + 0.6 * duration, hand)
        self._set_truth(self.now, goal)
        self._reaches.append(Reach(goal, self.now, self.now + duration, hand))
        self.now += duration
        return self

    def point_at(self, target, distance: float = 0.3, duration: float = 1.0, look: bool = True,
                 hand: str = "right", scatter_deg: float = POINT_SIGMA_DEG) -> Script:
        """Point the index finger at a goal (by name) or a point, looking at it unless ``look`` is False,
        as people point: the fingertip on the line from the eyes (the HMD) to the target, ``distance``
        [m] short of it, the line off the target by a Rayleigh-distributed angle of scale
        ``scatter_deg`` (real pointing's spread, :data:`~hair.human.model.POINT_SIGMA_DEG`; 0:
        exact), drawn from the script's generator; the finger's own axis points where the arm holds it,
        some 20 degrees off, as in real pointing. The worker reaches for nothing (no ground-truth goal)."""
        duration = self._duration(duration)
        if not (isinstance(distance, (int, float)) and math.isfinite(distance) and distance > 0):
            raise InvalidInputError(f"distance must be a finite length > 0 m, got {distance!r}")
        if not (isinstance(scatter_deg, (int, float)) and math.isfinite(scatter_deg) and scatter_deg >= 0):
            raise InvalidInputError(f"scatter_deg must be a finite angle >= 0 [deg], got {scatter_deg!r}")
        end, _ = self._target(target)
        t0 = self.now
        line, miss = self._line(end, distance, scatter_deg)
        self._hand(hand).pointed = (end, float(distance), float(scatter_deg), miss)
        self._aim(end, distance, line, duration, hand)
        if look:
            self._look(t0 - self.gaze_lead, end)
        return self

    def reaim(self, duration: float = 0.3, hand: str = "right") -> Script:
        """Aim again at what ``hand`` last pointed at, as a person does whose point the robot did not take
        (its hologram shows what it took), with a fresh draw of the scatter. A person keeps an aim the
        robot took; the script cannot see the robot, so it keeps the nearer of the two aims to the target
        (the nearer is the one within the gate, if either is). The real study scored one confirmed point
        per target, so the scatter is that of a single aim."""
        duration = self._duration(duration)
        pointed = self._hand(hand).pointed
        if pointed is None:
            raise InvalidInputError(f"reaim: the {hand} hand has not pointed (point_at first)")
        end, distance, scatter_deg, miss = pointed
        line, new_miss = self._line(end, distance, scatter_deg)
        if new_miss >= miss:  # the first aim was the better: hold it
            return self.hold(duration)
        self._hand(hand).pointed = (end, distance, scatter_deg, new_miss)
        return self._aim(end, distance, line, duration, hand)

    def _line(self, end: np.ndarray, distance: float, scatter_deg: float) -> tuple[np.ndarray, float]:
        """The line from the eyes the fingertip is put on (unit), and its angle off the target [rad]."""
        aim = end - self._eye()
        reach = float(np.linalg.norm(aim))
        if reach <= distance:
            raise InvalidInputError(f"point_at: the target is {reach:.2f} m from the eyes, within distance {distance} m")
        line = scattered(aim / reach, math.radians(scatter_deg), self._rng) if scatter_deg > 0 else aim / reach
        return line, math.acos(min(1.0, float(line @ aim) / reach))

    def _eye(self) -> np.ndarray:
        return self._body_pos + yaw_matrix(float(self._yaw.final()[0])) @ HEAD_OFFSET

    def _aim(self, end: np.ndarray, distance: float, line: np.ndarray, duration: float, hand: str) -> Script:
        """Move the fingertip onto ``line`` from the eyes, ``distance`` short of the target ``end``."""
        eye = self._eye()
        palm = palm_for_tip(self._to_body(eye + (float(np.linalg.norm(end - eye)) - distance) * line), hand)
        self._hand(hand).track.move(self.now, self.now + duration, palm)
        self._shape("point", self.now, self.now + 0.6 * duration, hand)
        self._set_truth(self.now, None)
        self.now += duration
        return self

    def lift(self, height: float = 0.12, duration: float = 0.35, hand: str = "right") -> Script:
        """Lift the hand straight up by ``height`` [m], off the object it rests on; between goals, so
        the worker heads for none."""
        duration = self._duration(duration)
        if not (math.isfinite(height) and height > 0):
            raise InvalidInputError(f"height must be a finite height > 0 m, got {height!r}")
        h = self._hand(hand)
        h.track.move(self.now, self.now + duration, h.track.final() + np.array([0.0, 0.0, height]))
        self._set_truth(self.now, None)
        self.now += duration
        return self

    def visit(self, goals, duration: float = 1.2, hold: float = 0.8, lift: float = 0.05,
              lift_duration: float = 0.15, hand: str = "right") -> Script:
        """Reach each goal in turn and rest on it for ``hold``, lifting the hand ``lift`` [m] off each
        object before heading for the next (as a hand moving between objects does)."""
        for k, goal in enumerate(goals):
            if k:
                self.lift(lift, duration=lift_duration, hand=hand)
            self.reach(goal, duration=duration, hand=hand).hold(hold)
        return self

    def retract(self, duration: float = 1.0, hand: str = "right") -> Script:
        """Bring the hand back to rest (no goal)."""
        duration = self._duration(duration)
        h = self._hand(hand)
        h.track.move(self.now, self.now + duration, h.rest)
        self._shape("open", self.now, self.now + 0.6 * duration, hand)
        self._set_truth(self.now, None)
        self.now += duration
        return self

    def look_at(self, target, duration: float | None = None) -> Script:
        """Turn the gaze to a goal or point now; takes ``duration`` (default: one gaze shift)."""
        point, _ = self._target(target)
        self._look(self.now, point)
        self.now = max(self.now + (duration or 0.0), self._gaze.end_time)
        return self

    def turn_head(self, yaw: float, pitch: float = 0.5, duration: float = 0.6) -> Script:
        """Point the HMD at ``yaw`` left of the body's forward axis, ``pitch`` down [rad]."""
        duration = self._duration(duration)
        direction = yaw_pitch_matrix(yaw, pitch)[:, 0]
        t0 = max(self.now, self._gaze.end_time)
        self._gaze.move(t0, t0 + duration, direction)
        self.now = t0 + duration
        return self

    def turn_body(self, angle: float, duration: float = 3.0) -> Script:
        """Turn on the spot by ``angle`` [rad] (positive: to the left), carrying hand and gaze; the worker
        heads for no goal while turning."""
        duration = self._duration(duration)
        if not math.isfinite(angle):
            raise InvalidInputError(f"angle must be finite, got {angle}")
        yaw = float(self._yaw.final()[0])
        self._yaw.move(self.now, self.now + duration, np.array([yaw + angle]))
        self._set_truth(self.now, None)
        self.now += duration
        return self

    def lean(self, forward: float = 0.0, left: float = 0.0, down: float = 0.0, duration: float = 0.5) -> Script:
        """Move the torso and the head (the HMD with them) to ``forward``, ``left`` and ``down`` [m] of
        where the worker stands, in the body's frame, over ``duration``: lean in over the table, or step
        aside; ``lean()`` stands up straight again. The hands keep their scripted paths (the arms make up
        the lean), so a reach still ends on its goal."""
        duration = self._duration(duration)
        offset = np.array([forward, left, -down], float) if all(
            isinstance(v, (int, float)) and math.isfinite(v) for v in (forward, left, down)) else None
        if offset is None or np.linalg.norm(offset) > 0.6:
            raise InvalidInputError(f"a lean must be finite and at most 0.6 m, got forward={forward!r}, "
                                    f"left={left!r}, down={down!r}")
        if self._lean is None:
            self._lean = Track(np.zeros(3))
        t0 = max(self.now, self._lean.end_time)
        self._lean.move(t0, t0 + duration, offset)
        self.now = t0 + duration
        return self

    def hand_pose(self, name: str, duration: float = 0.3, hand: str = "right") -> Script:
        """Change the hand's pose (open, pre_grasp, grasp, point, stop) over ``duration``."""
        duration = self._duration(duration)
        self._shape(name, self.now, self.now + duration, hand)
        self.now += duration
        return self

    def _shape(self, name: str, t0: float, t1: float, hand: str = "right") -> None:
        h = self._hand(hand)
        new = hand_pose(name)
        old = hand_pose(h.pose_name)
        h.poses.append((t0, t1, old, new))
        h.pose_names.append(name)
        h.pose_name = name

    def lose_tracking(self, duration: float, at: float | None = None, hand: str = "right") -> Script:
        """Hand tracking is lost for ``duration`` from ``at`` (default: now); the clock does not move,
        so the next actions happen while the hand is unseen."""
        duration = self._duration(duration)
        start = self.now if at is None else float(at)
        self._hand(hand).lost.append((start, start + duration))
        return self

    def build(self) -> Motion:
        """The compiled motion, lasting until the last action ends."""
        right, left = self._hands["right"], self._hands.get("left")
        end = max(self.now, self._gaze.end_time, self._yaw.end_time, *(h.track.end_time for h in self._hands.values()),
                  self._lean.end_time if self._lean is not None else 0.0)
        left_motion = None if left is None else HandMotion(left.track, tuple(left.poses), tuple(left.pose_names),
                                                           tuple(left.lost))
        return Motion(end, self._body_pos.copy(), self._yaw, right.track, self._gaze, tuple(right.poses),
                      tuple(right.lost), tuple(self._truth), tuple(self._reaches), tuple(right.pose_names), left_motion,
                      self._lean)
