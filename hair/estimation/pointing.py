"""Pointing calibrated per person: a yaw and pitch gain and offset fitted in closed form from a few pointings
at known goals (a headset app's "point at the cube" step), applied to every ray after.

People point with a systematic error of their own, on top of the scatter of each pointing: some aim a
few degrees left or low of every target, and some overshoot targets far to the side (a gain). The
error is modelled in the yaw and pitch of the ray, about the person's own mean pointing direction:

    yaw_target - yaw_ref = yaw_gain * (yaw_ray - yaw_ref) + yaw_offset     (the same for pitch)

and each of the two lines is fitted by least squares. With fewer than three pointings, or pointings
spread over less than 5 degrees in that angle, the gain cannot be told from the scatter and only the
offset is fitted (gain 1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hair.errors import InvalidInputError

__all__ = ["PointingCalibration"]

_MIN_SPREAD_RAD = math.radians(5.0)
_GAIN_RANGE = (0.5, 2.0)


def _angles(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Yaw (about world z, from +x) and pitch (up from the horizontal) of unit directions, shape (N, 3)."""
    return np.arctan2(d[:, 1], d[:, 0]), np.arctan2(d[:, 2], np.hypot(d[:, 0], d[:, 1]))


def _wrap(a: np.ndarray | float) -> np.ndarray | float:
    return (np.asarray(a) + math.pi) % (2.0 * math.pi) - math.pi


def _line(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Gain and offset of y = gain x + offset (least squares), or gain 1 where x does not spread."""
    if len(x) >= 3 and float(np.ptp(x)) >= _MIN_SPREAD_RAD:
        gain, offset = np.polyfit(x, y, 1)
        if _GAIN_RANGE[0] <= gain <= _GAIN_RANGE[1]:
            return float(gain), float(offset)
    return 1.0, float(np.mean(y - x))


@dataclass(frozen=True)
class PointingCalibration:
    """One person's pointing correction (:meth:`fit`); the default corrects nothing.

    Attributes:
        yaw_ref, pitch_ref: The person's mean pointing direction during the fit [rad].
        yaw_gain, pitch_gain: How the person's pointing spreads against the targets' (1: as far).
        yaw_offset, pitch_offset: The person's systematic error [rad], added back.
    """

    yaw_ref: float = 0.0
    pitch_ref: float = 0.0
    yaw_gain: float = 1.0
    pitch_gain: float = 1.0
    yaw_offset: float = 0.0
    pitch_offset: float = 0.0

    def __post_init__(self) -> None:
        for name in ("yaw_ref", "pitch_ref", "yaw_gain", "pitch_gain", "yaw_offset", "pitch_offset"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value)):
                raise InvalidInputError(f"{name} must be a finite number, got {value!r}")
        for name in ("yaw_gain", "pitch_gain"):
            if not _GAIN_RANGE[0] <= getattr(self, name) <= _GAIN_RANGE[1]:
                raise InvalidInputError(f"{name} must lie in {list(_GAIN_RANGE)}, got {getattr(self, name)!r}")

    @classmethod
    def fit(cls, rays: np.ndarray, targets: np.ndarray) -> PointingCalibration:
        """The correction that best maps ``rays`` onto ``targets``.

        Args:
            rays: Shape (N, 2, 3): each pointing's origin and direction, as
                :func:`hair.estimation.actions.pointing_ray` gives them.
            targets: Shape (N, 3): the point each pointing was aimed at [m].
        """
        r, p = np.asarray(rays, float), np.asarray(targets, float)
        if r.ndim != 3 or r.shape[1:] != (2, 3) or len(r) < 1:
            raise InvalidInputError(f"rays must have shape (N, 2, 3) with N >= 1, got {r.shape}")
        if p.shape != (len(r), 3):
            raise InvalidInputError(f"targets must have shape ({len(r)}, 3), one per ray, got {p.shape}")
        if not (np.isfinite(r).all() and np.isfinite(p).all()):
            raise InvalidInputError("rays and targets must be finite")
        d = r[:, 1] / np.linalg.norm(r[:, 1], axis=1, keepdims=True)
        to = p - r[:, 0]
        dist = np.linalg.norm(to, axis=1)
        if (dist < 1e-6).any() or (np.linalg.norm(r[:, 1], axis=1) < 1e-9).any():
            raise InvalidInputError("each ray needs a direction and a target away from its origin")
        (ry, rp), (ty, tp) = _angles(d), _angles(to / dist[:, None])
        yaw_ref = float(np.arctan2(np.sin(ry).mean(), np.cos(ry).mean()))
        pitch_ref = float(rp.mean())
        yg, yo = _line(_wrap(ry - yaw_ref), _wrap(ty - yaw_ref))
        pg, po = _line(rp - pitch_ref, tp - pitch_ref)
        return cls(yaw_ref, pitch_ref, yg, pg, yo, po)

    def correct(self, ray: np.ndarray) -> np.ndarray:
        """The corrected ray, shape (2, 3): the same origin, the direction turned by the person's error."""
        r = np.asarray(ray, float)
        if r.shape != (2, 3) or not np.isfinite(r).all() or np.linalg.norm(r[1]) < 1e-9:
            raise InvalidInputError(f"ray must be a finite (2, 3) origin and direction, got shape {r.shape}")
        (yaw,), (pitch,) = _angles(r[1:2] / np.linalg.norm(r[1]))
        yaw = self.yaw_ref + self.yaw_gain * float(_wrap(yaw - self.yaw_ref)) + self.yaw_offset
        pitch = self.pitch_ref + self.pitch_gain * (pitch - self.pitch_ref) + self.pitch_offset
        pitch = min(max(pitch, -math.pi / 2), math.pi / 2)
        out = np.array([r[0], [math.cos(pitch) * math.cos(yaw), math.cos(pitch) * math.sin(yaw), math.sin(pitch)]])
        out.setflags(write=False)
        return out
