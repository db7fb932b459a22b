"""Shared value types: goals, observations and estimates.

All vectors are in the world frame [m], z up. Arrays held by these types are read-only copies, so a value
can be shared between the estimator, the robot and the recorder without defensive copying.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from hair.errors import InvalidInputError

__all__ = ["ACTIONS", "HANDS", "HMD_RATE_HZ", "IRRATIONAL", "NAN_POINT", "UNKNOWN", "Action", "Estimate", "Goal", "Intrinsics", "Observation", "as_vector3", "check_number"]

UNKNOWN = "unknown"
"""Label of the state G_?: the worker's goal is not known."""
IRRATIONAL = "irrational"
"""Label of the state G_x: the worker moves towards no goal."""
ACTIONS = ("open", "pre_grasp", "grasp", "point", "stop")
"""Hand actions the classifier names (the paper's: intention to grasp, grasped, pointing, stop; plus an
open hand), in :attr:`Action.probs` order, then ``"unknown"``."""


NAN_POINT = (math.nan, math.nan, math.nan)
"""A point that is not there (a lost hand, no gaze), as a row of an array of points."""
MAX_COORD = 1000.0
"""The largest coordinate a position or direction may have [m]: a cell is not a kilometre across, and a
garbled sample (1e300) would overflow the estimator's arithmetic into NaN for every later estimate."""


def as_vector3(value: object, name: str) -> np.ndarray:
    """Return ``value`` as a read-only float array of shape (3,), or raise naming ``name``."""
    try:
        vec = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name} must be a 3-vector of numbers, got {value!r}") from exc
    if vec.shape != (3,):
        raise InvalidInputError(f"{name} must have shape (3,), got shape {vec.shape}: {value!r}")
    x, y, z = vec.tolist()  # plain floats: cheaper than numpy's reductions for three numbers
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
        raise InvalidInputError(f"{name} must be finite, got {[x, y, z]}")
    if abs(x) > MAX_COORD or abs(y) > MAX_COORD or abs(z) > MAX_COORD:
        raise InvalidInputError(f"{name} must lie within {MAX_COORD:g} m of the origin, got {[x, y, z]} "
                                "(a garbled sample or a unit error)")
    vec.setflags(write=False)
    return vec


def check_number(value: object, name: str, low: float = -math.inf, high: float = math.inf,
                 low_open: bool = False) -> float:
    """``value`` as a float if it is a finite number in [low, high] (``low`` excluded with
    ``low_open``), else an error naming ``name``, the value and the range."""
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if ok and (value < low or value > high or (low_open and value == low)):
        ok = False
    if not ok:
        lo = "" if low == -math.inf else f"{'>' if low_open else '>='} {low:g}"
        hi = "" if high == math.inf else f"<= {high:g}"
        bounds = " and ".join(b for b in (lo, hi) if b)
        raise InvalidInputError(f"{name} must be a finite number{' ' + bounds if bounds else ''}, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class Goal:
    """A goal object the worker may reach for.

    Attributes:
        id: Unique name, e.g. ``"cube"``. ``"unknown"`` and ``"irrational"`` are reserved.
        position: Goal point in the world frame [m]. Shape (3,).
    """

    id: str
    position: np.ndarray

    def __post_init__(self) -> None:
        if not isinstance(self.id, str) or not self.id:
            raise InvalidInputError(f"Goal.id must be a non-empty string, got {self.id!r}")
        if self.id in (UNKNOWN, IRRATIONAL):
            raise InvalidInputError(
                f"Goal.id {self.id!r} is reserved for an estimator state; choose another name"
            )
        object.__setattr__(self, "position", as_vector3(self.position, f"Goal({self.id!r}).position"))



HMD_RATE_HZ = 60.0
"""The HMD's sample rate where none is given [Hz] (the paper's HoloLens 2 runs at 60 Hz)."""
HANDS = ("right", "left")
"""The hands, by the names everything keyed by hand uses (a trace's columns, the estimate table's action
columns, a reading's actions, the recording's entities). With one hand tracked, it is ``right``."""


@dataclass(frozen=True)
class Observation:
    """One HMD sample: what the estimator sees at time ``t``.

    Attributes:
        t: Sample time [s].
        hand: Hand point (wrist/palm keypoint) [m], shape (3,); None while hand tracking is lost. With
            both hands tracked, the right hand.
        head: HMD position [m], shape (3,); None when unavailable (then ``gaze`` is None too).
        gaze: HMD forward axis, shape (3,), normalised here; None when unavailable.
        keypoints: The 21 tracked hand joints [m], shape (21, 3) (order: hair.human.hand), for the hand
            action; None when not tracked or not recorded. The goal estimator uses ``hand`` alone.
        left_hand: The left hand's point [m], shape (3,), when both hands are tracked; None otherwise
            (or while it is lost). :class:`~hair.estimation.TwoHandEstimator` uses it; GoalEstimator
            does not.
        left_keypoints: The left hand's 21 joints, as ``keypoints`` (then ``keypoints`` are the right
            hand's), for its hand action (``ActionClassifier(hand="left")``).
        eye_origin, eye_gaze: An eye tracker's gaze ray (XR_EXT_eye_gaze_interaction), both or neither;
            None while it reports none (a blink). The estimator reads ``head`` and ``gaze``;
            :meth:`with_eyes` puts the eye ray there (``hair estimate --gaze eyes``, ``hair live --gaze eyes``).

    Code that treats the hands alike reads them by name, :meth:`point` and :meth:`joints`; the fields
    are the constructor's (``hand`` stays the one hand a GoalEstimator reads).
    """

    t: float
    hand: np.ndarray | None = None
    head: np.ndarray | None = None
    gaze: np.ndarray | None = None
    keypoints: np.ndarray | None = None
    left_hand: np.ndarray | None = None
    left_keypoints: np.ndarray | None = None
    eye_origin: np.ndarray | None = None
    eye_gaze: np.ndarray | None = None

    def __post_init__(self) -> None:
        try:
            t = float(self.t)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(f"Observation.t must be a number, got {self.t!r}") from exc
        if not np.isfinite(t):
            raise InvalidInputError(f"Observation.t must be finite, got {t}")
        object.__setattr__(self, "t", t)
        if self.hand is not None:
            object.__setattr__(self, "hand", as_vector3(self.hand, "Observation.hand"))
        if self.left_hand is not None:
            object.__setattr__(self, "left_hand", as_vector3(self.left_hand, "Observation.left_hand"))
        for origin, ray in (("head", "gaze"), ("eye_origin", "eye_gaze")):
            self._ray(origin, ray)
        for name in ("keypoints", "left_keypoints"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, _joints(getattr(self, name), f"Observation.{name}"))

    def _ray(self, origin: str, ray: str) -> None:
        """Validate a ray's origin and direction (given together or both None; the direction normalised)."""
        if (getattr(self, origin) is None) != (getattr(self, ray) is None):
            raise InvalidInputError(
                f"Observation.{origin} and Observation.{ray} must be given together or both be None, "
                f"got {origin}={getattr(self, origin)!r}, {ray}={getattr(self, ray)!r}"
            )
        if getattr(self, origin) is None:
            return
        object.__setattr__(self, origin, as_vector3(getattr(self, origin), f"Observation.{origin}"))
        gaze = as_vector3(getattr(self, ray), f"Observation.{ray}")
        gx, gy, gz = gaze.tolist()
        norm = math.sqrt(gx * gx + gy * gy + gz * gz)
        if norm < 1e-9:
            raise InvalidInputError(f"Observation.{ray} must be a non-zero direction, got {gaze.tolist()} (norm {norm:g})")
        unit = gaze / norm
        unit.setflags(write=False)
        object.__setattr__(self, ray, unit)

    def with_eyes(self) -> Observation:
        """This sample with the eye-gaze ray as its gaze (``head`` its origin, ``gaze`` its direction; none
        while the eye tracker reports none). A copy; the fields are valid already."""
        out = object.__new__(type(self))
        fields = out.__dict__
        fields.update(self.__dict__)
        fields["head"], fields["gaze"] = self.eye_origin, self.eye_gaze
        return out

    def point(self, side: str) -> np.ndarray | None:
        """The point of the hand ``side`` (``right``: ``hand``, ``left``: ``left_hand``)."""
        return self.hand if side == "right" else self.left_hand if side == "left" else _no_hand(side)

    def joints(self, side: str) -> np.ndarray | None:
        """The 21 joints of the hand ``side`` (``right``: ``keypoints``, ``left``: ``left_keypoints``)."""
        return self.keypoints if side == "right" else self.left_keypoints if side == "left" else _no_hand(side)

    def without_gaze(self) -> Observation:
        """This sample read as one without head and gaze (a copy; the fields are valid already, so it
        skips the validation ``dataclasses.replace`` repeats, a few microseconds of every sample)."""
        out = object.__new__(type(self))
        fields = out.__dict__
        fields.update(self.__dict__)
        fields["head"] = fields["gaze"] = None
        return out


def _no_hand(side: object) -> None:
    raise InvalidInputError(f"hand must be one of {list(HANDS)}, got {side!r}")


def _joints(value: object, name: str) -> np.ndarray:
    """21 hand joints as a read-only (21, 3) float array, or an error naming ``name``."""
    try:
        kp = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name} must be numbers, got {value!r}") from exc
    if kp.shape != (21, 3):
        raise InvalidInputError(f"{name} must have shape (21, 3), got {kp.shape}")
    # The sum is finite exactly when every entry is (barring overflow, which the full check settles).
    if not math.isfinite(float(kp.sum())) and not np.isfinite(kp).all():
        bad = sorted({int(i) for i in np.argwhere(~np.isfinite(kp))[:, 0]})
        raise InvalidInputError(f"{name} must be finite; keypoints {bad} are not")
    if float(np.abs(kp).max()) > MAX_COORD:
        bad = sorted({int(i) for i in np.argwhere(np.abs(kp) > MAX_COORD)[:, 0]})
        raise InvalidInputError(f"{name} must lie within {MAX_COORD:g} m of the origin; keypoints {bad} do not")
    kp.setflags(write=False)
    return kp


class Estimate(NamedTuple):
    """The estimator's belief after one sample (a NamedTuple: one is made per HMD sample).

    Attributes:
        t: Time of the sample [s].
        probs: P(state), one entry per goal in ``goal_ids`` order, then unknown, then irrational.
            Shape (g + 2,), sums to 1, read-only.
        goal_ids: The estimator's goals, in the order of ``probs``.
        state: MAP state: a goal id, ``"unknown"`` or ``"irrational"``.
        updated: False when the sample brought no update (hand lost or not moved); the belief stands.
        validation: The validation vector v of the last update, shape (g,); NaN for a goal added since
            (and for every goal before the first update).
        phi: Max over goals of the mean of v over the last m updates (the rationality indicator).
        hand: Which hand the estimate is for, ``"right"`` or ``"left"``, from a
            :class:`~hair.estimation.TwoHandEstimator`; None from a one-hand GoalEstimator.
    """

    t: float
    probs: np.ndarray
    goal_ids: tuple[str, ...]
    state: str
    updated: bool
    validation: np.ndarray
    phi: float = 0.0
    hand: str | None = None

    @property
    def labels(self) -> tuple[str, ...]:
        """State labels in ``probs`` order."""
        return (*self.goal_ids, UNKNOWN, IRRATIONAL)

    def prob(self, state: str) -> float:
        """Probability of one state by its label."""
        labels = self.labels
        if state not in labels:
            raise InvalidInputError(f"state {state!r} is not one of {list(labels)}")
        return float(self.probs[labels.index(state)])

    @property
    def goal(self) -> str | None:
        """The estimated goal id, or None when the state is unknown or irrational."""
        return self.state if self.state in self.goal_ids else None


class Action(NamedTuple):
    """The hand action after one sample (see :mod:`hair.estimation.actions`).

    Attributes:
        t: Time of the sample [s].
        label: The reported action (one of :data:`ACTIONS`, or ``"unknown"`` while the hand is not seen
            or matches no action); it changes only once the new action has led for the classifier's hold.
        probs: P(action) of this sample alone, :data:`ACTIONS` then unknown. Shape (6,), read-only.
        seen: Whether the sample had hand keypoints.
        flinch: Whether the label is ``stop`` because the hand was just snatched back towards the worker
            (a fright, read as a stop), not because of the hand's shape.
        ray: While the label is ``point``: the pointing ray (:func:`hair.estimation.actions.pointing_ray`),
            origin (the eye, or the index MCP without a head) and unit direction (through the index
            fingertip), shape (2, 3); else None.
    """

    t: float
    label: str
    probs: np.ndarray
    seen: bool
    flinch: bool = False
    ray: np.ndarray | None = None

    @property
    def labels(self) -> tuple[str, ...]:
        return (*ACTIONS, UNKNOWN)


class Intrinsics(NamedTuple):
    """Pinhole intrinsics of a depth (or RGB-D) camera, in pixels; OpenCV axes (x right, y down,
    z forward), pixel (u, v) covering [u, u + 1) x [v, v + 1)."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @classmethod
    def from_fovy(cls, width: int, height: int, fovy_deg: float) -> Intrinsics:
        """Square pixels, principal point at the image centre, vertical field of view ``fovy_deg``."""
        if not 0.0 < fovy_deg < 180.0:
            raise InvalidInputError(f"fovy_deg must be in (0, 180), got {fovy_deg!r}")
        f = 0.5 * height / math.tan(math.radians(fovy_deg) / 2.0)
        return cls(int(width), int(height), f, f, 0.5 * width, 0.5 * height)
