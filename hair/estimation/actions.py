"""Hand action classification from the 21 hand keypoints (the paper's "Action Estimation").

The paper classifies the intention to grasp (``pre_grasp``), a grasp (``grasp``), pointing (``point``)
and the stop gesture (``stop``) from 21 tracked hand joints; we add the relaxed ``open`` hand. numpy only,
like the rest of hair.estimation, so it runs on recorded or live hand tracking as well as in the workcell.

Features, invariant to where the hand is and how it is turned:

- the **curl** of each finger [rad]: the angle between its base direction (the palm from the wrist to
  the finger's MCP; the thumb's first bone) and the chord from its MCP to its tip, over baselines of
  5-10 cm so that tracking noise of a few millimetres barely moves it; for the four fingers signed and
  in the flexion plane (base direction and palm normal), so that noise does not bias a straight
  finger towards curled;
- for the stop gesture, the hand's **orientation**: how far the fingers point up (the wrist-to-middle-MCP
  direction against world +z) and how far the palm faces away from the HMD.

Each shape (open, pre-grasp, grasp, point) has a prototype curl vector; a sample's likelihood of a shape
is Gaussian in the distance to its prototype, with a constant ``unknown`` likelihood for hands that match
none. ``stop`` is the open shape held fingers-up with the palm shown away from the worker (towards the
robot); an open hand held any other way is ``open``. The reported label changes only once a new label
has led for ``hold_s``, so single noisy samples do not flip it.

Keypoint order: hair.human.hand (wrist; thumb CMC, MCP, IP, tip; index MCP, PIP, DIP, tip; middle; ring;
little), the usual hand-tracking order.

A left hand is classified as the right hand it mirrors to (``ActionClassifier(hand="left")``): the
keypoints and the HMD position reflected in the world's x-z plane (y -> -y). A reflection keeps every
angle and distance the features use ("up" along +z, the palm's facing and speed against the HMD) and
turns a left hand into a right one.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hair.errors import InvalidInputError
from hair.estimation.pointing import PointingCalibration  # one person's pointing, fitted
from hair.types import ACTIONS, UNKNOWN, Action, as_vector3

__all__ = [
    "POINT_GATE_DEG",
    "SHAPES",
    "ActionClassifier",
    "PointingCalibration",
    "curls",
    "either_hand",
    "one_action",
    "orientation",
    "pointed_goal",
    "pointing_ray",
]

_CHORDS = ((1, 2, 4),) + tuple((0, 5 + 4 * f, 8 + 4 * f) for f in range(4))
"""Per finger (thumb, index, middle, ring, little): the keypoints (a, b, tip) whose angle between a->b
(the thumb's first bone; the palm from the wrist to the finger's MCP) and b->tip (the chord to the tip)
measures its curl. Long baselines (5-10 cm), so tracking noise of a few millimetres barely moves it."""

SHAPES: dict[str, tuple[float, float, float, float, float]] = {
    "open": (0.0, 0.09, 0.09, 0.09, 0.09),
    "pre_grasp": (0.27, 0.66, 0.64, 0.645, 0.66),
    "grasp": (0.83, 1.82, 1.82, 1.84, 1.87),
    "point": (0.83, 0.0, 2.37, 2.4, 2.43),
}
"""Prototype curls [rad] (thumb, index, middle, ring, little) of the hand shapes; the stop gesture has
the open shape. Matched to the workcell hand's named poses (a test checks they classify as their names)."""


def _check_keypoints(keypoints: object) -> np.ndarray:
    kp = np.asarray(keypoints, dtype=float)
    if kp.shape != (21, 3):
        raise InvalidInputError(f"hand keypoints must have shape (21, 3), got {kp.shape}")
    if not np.isfinite(kp).all():
        bad = sorted({int(i) for i in np.argwhere(~np.isfinite(kp))[:, 0]})
        raise InvalidInputError(f"hand keypoints must be finite; keypoints {bad} are not")
    return kp


def _head_point(head: object) -> tuple[float, float, float]:
    """The HMD position as three finite floats (a fast path for the usual (3,) float array)."""
    if isinstance(head, np.ndarray) and head.shape == (3,) and head.dtype == np.float64:
        x, y, z = head.tolist()
        if math.isfinite(x) and math.isfinite(y) and math.isfinite(z):
            return x, y, z
    return tuple(as_vector3(head, "head").tolist())


def _palm(p: list) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """(normal, centre) of the palm from keypoint rows: the normal (index MCP - wrist) x (little MCP -
    wrist), out of the palm of a right hand (the side the fingers curl to), unnormalised; the centre the
    mean of the wrist and the four MCPs (the estimator's hand point)."""
    (wx, wy, wz), (ix, iy, iz), (mx, my, mz), (rx, ry, rz), (lx, ly, lz) = p[0], p[5], p[9], p[13], p[17]
    ax, ay, az, bx, by, bz = ix - wx, iy - wy, iz - wz, lx - wx, ly - wy, lz - wz
    normal = (ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx)
    centre = ((wx + ix + mx + rx + lx) / 5, (wy + iy + my + ry + ly) / 5, (wz + iz + mz + rz + lz) / 5)
    return normal, centre


def curls(keypoints: np.ndarray) -> np.ndarray:
    """Curl of each finger [rad], thumb, index, middle, ring, little: the angle between the finger's base
    direction and the chord from its MCP to its tip, for the four fingers signed (positive towards the
    palm) and measured in the plane of the base direction and the palm normal. 0 for a straight finger.
    Shape (5,)."""
    return _curls(_check_keypoints(keypoints))


def _curls(kp: np.ndarray | list) -> np.ndarray:
    p = kp.tolist() if isinstance(kp, np.ndarray) else kp  # plain floats beat numpy's per-call overhead here
    (nx, ny, nz), _ = _palm(p)
    out = []
    for k, (a, b, tip) in enumerate(_CHORDS):
        (ax, ay, az), (bx, by, bz), (tx, ty, tz) = p[a], p[b], p[tip]
        ux, uy, uz, vx, vy, vz = bx - ax, by - ay, bz - az, tx - bx, ty - by, tz - bz
        ul = math.sqrt(ux * ux + uy * uy + uz * uz) or 1e-12
        ux, uy, uz = ux / ul, uy / ul, uz / ul
        along = ux * vx + uy * vy + uz * vz
        if k == 0:  # the thumb curls across the palm, not in one plane with it: the unsigned angle
            vl = math.sqrt(vx * vx + vy * vy + vz * vz) or 1e-12
            out.append(math.acos(min(1.0, max(-1.0, along / vl))))
            continue
        # Fingers: the signed angle in the plane of the base direction and the palm normal, positive
        # towards the palm; noise off that plane does not count, noise in it averages out.
        dot = nx * ux + ny * uy + nz * uz
        px, py, pz = nx - dot * ux, ny - dot * uy, nz - dot * uz
        pl = math.sqrt(px * px + py * py + pz * pz) or 1e-12
        out.append(math.atan2((px * vx + py * vy + pz * vz) / pl, along))
    return np.array(out)


def orientation(keypoints: np.ndarray, head: np.ndarray | None) -> tuple[float, float]:
    """(up, facing): the cosine between the fingers' direction (wrist to middle MCP) and world +z, and
    between the palm's normal and the direction from the HMD to the palm (1: shown straight away from
    the worker; 0 without a head position). For a right hand."""
    return _orientation(_check_keypoints(keypoints), None if head is None else _head_point(head))


def _orientation(kp: np.ndarray | list, head: tuple[float, float, float] | None) -> tuple[float, float]:
    p = kp.tolist() if isinstance(kp, np.ndarray) else kp
    (wx, wy, wz), (mx, my, mz) = p[0], p[9]
    fx, fy, fz = mx - wx, my - wy, mz - wz
    up = fz / max(math.sqrt(fx * fx + fy * fy + fz * fz), 1e-12)
    if head is None:
        return up, 0.0
    (nx, ny, nz), (cx, cy, cz) = _palm(p)
    px, py, pz = cx - head[0], cy - head[1], cz - head[2]
    norm = math.sqrt((nx * nx + ny * ny + nz * nz) * (px * px + py * py + pz * pz))
    return up, (nx * px + ny * py + nz * pz) / max(norm, 1e-24)


def _sigmoid(x: float) -> float:
    return 1.0 / (1.0 + math.exp(-max(min(x, 50.0), -50.0)))


@dataclass
class ActionClassifier:
    """Per-sample hand action from keypoints (and the HMD position, for the stop gesture).

    Args:
        sigma: Spread of a shape's curls around its prototype [rad] (per finger).
        unknown_sigmas: A hand further than this many sigmas (root-sum-square over the fingers) from
            every prototype is ``unknown``.
        up_min: Fingers count as up above this cosine with world +z.
        facing_min: The palm counts as shown away from the worker above this cosine.
        hold_s: A new label is reported once it has led for this long [s].
        flinch_speed: A hand snatched back towards the worker's head faster than this [m/s] is a
            flinch, a sign of fright the paper wants read as a stop: ``stop`` at once, held for
            ``flinch_hold_s`` [s] (inf: off). Reaches stay well below it (about 1 m/s at peak).
        flinch_hold_s: See ``flinch_speed``.
        hand: ``"right"`` or ``"left"``: which hand the keypoints are of (a left hand is mirrored into
            a right one first, see the module docstring).
        ray, eye_offset: The pointing ray (:func:`pointing_ray`): ``"eye"`` (from the eye, the HMD
            position moved by ``eye_offset`` in the head's frame, through the index fingertip) or
            ``"finger"`` (along the index finger).
    """

    sigma: float = 0.3
    unknown_sigmas: float = 4.0
    up_min: float = 0.6
    facing_min: float = 0.3
    hold_s: float = 0.1
    flinch_speed: float = 1.6
    flinch_hold_s: float = 1.0
    hand: str = "right"
    ray: str = "eye"
    eye_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if self.hand not in ("right", "left"):
            raise InvalidInputError(f"hand must be 'right' or 'left', got {self.hand!r}")
        if self.ray not in ("eye", "finger"):
            raise InvalidInputError(f"ray must be 'eye' or 'finger', got {self.ray!r}")
        self.eye_offset = as_vector3(self.eye_offset, "eye_offset")
        if not (isinstance(self.flinch_speed, (int, float)) and self.flinch_speed > 0 and not math.isnan(self.flinch_speed)):
            raise InvalidInputError(f"flinch_speed must be a speed > 0 [m/s] (inf: off), got {self.flinch_speed!r}")
        for name in ("sigma", "unknown_sigmas", "hold_s", "flinch_hold_s"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0) or (
                    name == "sigma" and value == 0):
                raise InvalidInputError(f"{name} must be a finite number {'>' if name == 'sigma' else '>='} 0, got {value!r}")
        for name in ("up_min", "facing_min"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and -1.0 <= value <= 1.0):
                raise InvalidInputError(f"{name} must be a cosine in [-1, 1], got {value!r}")
        self.reset()

    def reset(self) -> None:
        """Forget the label history."""
        self._label = UNKNOWN
        self._leader: str | None = None
        self._since = 0.0
        self._palm: tuple[float, tuple[float, float, float]] | None = None  # (t, palm) of the last seen sample
        self._flinch_until = -math.inf

    @property
    def labels(self) -> tuple[str, ...]:
        return (*ACTIONS, UNKNOWN)

    def probabilities(self, keypoints: np.ndarray | None, head: np.ndarray | None = None) -> np.ndarray:
        """P(action) of one sample, :data:`ACTIONS` then unknown (all unknown without keypoints)."""
        return self._evaluate(keypoints, head)[0]

    def _evaluate(self, keypoints, head) -> tuple[np.ndarray, tuple[float, float, float] | None,
                                                   tuple[float, float, float] | None]:
        """(probabilities, palm point, head point) of one sample; the points are None when absent."""
        if keypoints is None:
            out = np.zeros(len(ACTIONS) + 1)
            out[-1] = 1.0
            return out, None, None if head is None else _head_point(head)
        points = _check_keypoints(keypoints).tolist()
        hp = None if head is None else _head_point(head)
        if self.hand == "left":
            points = [[x, -y, z] for x, y, z in points]
            hp = None if hp is None else (hp[0], -hp[1], hp[2])
        c = _curls(points).tolist()
        up, facing = _orientation(points, hp)
        k = -0.5 / self.sigma**2
        like = {name: math.exp(k * sum((a - b) ** 2 for a, b in zip(proto, c))) for name, proto in SHAPES.items()}
        shown = _sigmoid((up - self.up_min) / 0.05) * _sigmoid((facing - self.facing_min) / 0.05)
        like["stop"] = like["open"] * shown
        like["open"] *= 1.0 - shown
        raw = [like[a] for a in ACTIONS] + [math.exp(-0.5 * self.unknown_sigmas**2)]
        total = sum(raw)
        return np.array([x / total for x in raw]), _palm(points)[1], hp

    def update(self, t: float, keypoints: np.ndarray | None, head: np.ndarray | None = None,
               head_rot: np.ndarray | None = None) -> Action:
        """Classify one sample; the reported label follows a new leader once it has led for ``hold_s``,
        except that a flinch reports ``stop`` at once. ``head_rot`` (the HMD's rotation) places the eye
        by ``eye_offset``."""
        if isinstance(t, bool) or not isinstance(t, (int, float)) or not math.isfinite(t):
            raise InvalidInputError(f"the sample time t must be a finite number [s], got {t!r}")
        probs, palm, hp = self._evaluate(keypoints, head)
        labels = self.labels
        leader = labels[int(np.argmax(probs))]
        if self._flinch(t, palm, hp):
            self._flinch_until = t + self.flinch_hold_s
        flinch = t < self._flinch_until
        if flinch:
            self._label, self._leader = "stop", None
        else:
            if leader == self._label:
                self._leader = None
            elif leader != self._leader:
                self._leader, self._since = leader, t
            if self._leader is not None and t - self._since >= self.hold_s - 1e-9:
                self._label, self._leader = self._leader, None
        probs.setflags(write=False)
        ray = None
        if self._label == "point" and keypoints is not None:
            ray = pointing_ray(keypoints, head, head_rot, self.eye_offset, ray=self.ray)
        return Action(float(t), self._label, probs, keypoints is not None, flinch, ray)

    def _flinch(self, t: float, palm: tuple[float, float, float] | None, head: tuple[float, float, float] | None) -> bool:
        """Whether the palm moved towards the head faster than ``flinch_speed`` since the previous
        sample (consecutive samples only, at most 0.1 s apart: a hand reappearing after a loss is no
        flinch)."""
        if palm is None or head is None or math.isinf(self.flinch_speed):
            self._palm = None
            return False
        last, self._palm = self._palm, (t, palm)
        if last is None or not 0.0 < t - last[0] <= 0.1:
            return False
        dt = t - last[0]
        tx, ty, tz = head[0] - palm[0], head[1] - palm[1], head[2] - palm[2]
        dist = math.sqrt(tx * tx + ty * ty + tz * tz) or 1e-12
        toward = ((palm[0] - last[1][0]) * tx + (palm[1] - last[1][1]) * ty + (palm[2] - last[1][2]) * tz) / (dist * dt)
        return toward > self.flinch_speed

    def run(self, samples: Sequence[tuple[float, np.ndarray | None, np.ndarray | None]]) -> list[Action]:
        """:meth:`update` over (t, keypoints, head) samples."""
        return [self.update(t, kp, head) for t, kp, head in samples]


POINT_GATE_DEG = 15.0
"""A goal is named by a pointing ray within this angle of it [deg], and only where no other goal is: the ray
from the HMD through the index fingertip missed the true target by a median 5.6 and a p90 of 12.2 degrees
over 1,754 real pointing movements (13 people, 27 targets 1.5-3.5 m away; docs/robot.md), so a goal within
15 degrees of the ray is consistent with being the one meant, and where two are, the pointing cannot tell
which."""


def pointing_ray(keypoints: np.ndarray, head: np.ndarray | None = None, head_rot: np.ndarray | None = None,
                 eye_offset: Sequence[float] = (0.0, 0.0, 0.0), eye: np.ndarray | None = None,
                 ray: str = "eye") -> np.ndarray | None:
    """The ray a person points along, origin and unit direction, shape (2, 3) (None where undefined).

    People aim by lining the fingertip up with the target as their eyes see it, not along the finger
    (Mayer et al., CHI 2015): the ray runs from the eye through the index fingertip. The eye is ``eye``
    (an eye-gaze origin) where given, else the HMD position ``head`` moved by ``eye_offset`` in the head's
    frame (``head_rot``: columns forward, left, up; without it the HMD position itself). With
    ``ray="finger"``, or without any head, the ray runs along the index finger, from its MCP through its
    tip. Only the index MCP and tip (keypoints 5 and 8 of the 21) are read, so a caller with fewer
    tracked joints may leave the others NaN."""
    if ray not in ("eye", "finger"):
        raise InvalidInputError(f"ray must be 'eye' or 'finger', got {ray!r}")
    kp = np.asarray(keypoints, dtype=float)
    if kp.ndim != 2 or kp.shape[1] != 3 or kp.shape[0] < 9:
        raise InvalidInputError(f"keypoints must have shape (21, 3), got {kp.shape}")
    mcp, tip = kp[5], kp[8]
    if not (np.all(np.isfinite(mcp)) and np.all(np.isfinite(tip))):
        raise InvalidInputError(f"keypoints: the index MCP and tip (5 and 8) must be finite, got {mcp}, {tip}")
    origin = mcp
    if ray == "eye" and (eye is not None or head is not None):
        if eye is not None:
            origin = np.asarray(as_vector3(eye, "eye"), float)
        else:
            origin = np.asarray(as_vector3(head, "head"), float)
            offset = np.asarray(as_vector3(eye_offset, "eye_offset"), float)
            if head_rot is not None and offset.any():
                origin = origin + np.asarray(head_rot, float).reshape(3, 3) @ offset
    d = tip - origin
    n = float(np.linalg.norm(d))
    if n < 1e-9:  # the fingertip at the eye: no line through both
        if origin is mcp:
            return None
        return pointing_ray(kp, ray="finger")
    out = np.array([origin, d / n])
    out.setflags(write=False)
    return out


def pointed_goal(ray: np.ndarray | None, goals: dict[str, Sequence[float]],
                 max_angle_deg: float = POINT_GATE_DEG) -> str | None:
    """The goal the pointing ray (:func:`pointing_ray`, :attr:`Action.ray`) aims at: the one goal within
    ``max_angle_deg`` of the ray, ahead of it, provided no other goal lies within that angle of it as seen
    from the ray's origin; else None. Two goals closer together than the gate, seen from the eye, cannot
    be told apart by real pointing (:data:`POINT_GATE_DEG`), so neither is ever named: a ray between them,
    or one that lands beside one of them by the pointing's scatter, names none."""
    if ray is None or not goals:
        return None
    origin, direction = np.asarray(ray, float)
    names = list(goals)
    to_goal = np.array([goals[n] for n in names], float) - origin
    dist = np.linalg.norm(to_goal, axis=1)
    cos = to_goal @ direction / np.maximum(dist, 1e-12)
    gate = math.cos(math.radians(max_angle_deg))
    inside = np.flatnonzero(cos >= gate)
    if inside.size != 1:
        return None
    k = int(inside[0])
    unit = to_goal / np.maximum(dist, 1e-12)[:, None]
    near = unit @ unit[k] >= gate  # the goals within the gate of goal k, k itself among them
    return names[k] if int(near.sum()) == 1 else None


def either_hand(right: Action, left: Action) -> Action:
    """One action for both hands, for a supervisor that takes one (``Coworker.decide``): a stop from
    either hand (a flinch first) wins, then pointing with either (the right on a tie), else the right
    hand's action, or the left's while the right is not seen. ``seen`` only while both hands are seen,
    so a hand out of view keeps a gesture stop on, as one lost hand does."""
    for label in ("stop", "point"):
        picked = [a for a in (right, left) if a.label == label]
        if picked:
            action = max(picked, key=lambda a: a.flinch)  # a flinch over a shown stop; else the right
            break
    else:
        action = right if right.seen or not left.seen else left
    return action._replace(seen=right.seen and left.seen)


def one_action(actions: dict[str, Action]) -> Action | None:
    """The action a supervisor takes from the hands' actions by hand (right, left): :func:`either_hand`
    of both where both are read, else the one there is (None for none)."""
    right, left = actions.get("right"), actions.get("left")
    if right is not None and left is not None:
        return either_hand(right, left)
    return right if right is not None else left
