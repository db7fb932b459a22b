"""A recording as arrays: what a head-mounted display would have seen, before it is resampled.

All readers produce this one shape, so resampling, goal finding and labelling exist once.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hair.errors import InvalidInputError
from hair.types import Observation

__all__ = ["Motion", "frame_change", "resample"]


@dataclass(frozen=True)
class Motion:
    """One recording: sample times [s] and, per sample, the head's position and forward axis and each
    hand's point [m, world frame, z up]; a row of NaN means that segment was not tracked at that sample.

    Attributes:
        source: The file it came from (for messages).
        t: Sample times, shape (n,), strictly increasing.
        head, forward: Shape (n, 3) each, or None when the recording has no head.
        hands: ``{"right": (n, 3), "left": (n, 3)}``, either or both.
        unit: The unit the file's lengths were read in, and how it was known (for messages).
    """

    source: str
    t: np.ndarray
    head: np.ndarray | None
    forward: np.ndarray | None
    hands: dict[str, np.ndarray] = field(default_factory=dict)
    unit: str = ""

    def __post_init__(self) -> None:
        n = self.t.shape[0]
        if self.t.ndim != 1 or n < 2 or not np.all(np.diff(self.t) > 0):
            raise InvalidInputError(f"{self.source}: needs at least two samples at increasing times, got {n}")
        for name, a in [("head", self.head), ("forward", self.forward), *self.hands.items()]:
            if a is not None and a.shape != (n, 3):
                raise InvalidInputError(f"{self.source}: {name} must have shape ({n}, 3), got {a.shape}")
        if not self.hands:
            raise InvalidInputError(f"{self.source}: no hand in the recording")
        unknown = set(self.hands) - {"right", "left"}
        if unknown:
            raise InvalidInputError(f"{self.source}: hands are 'right' and 'left', got {sorted(unknown)}")

    def observations(self) -> list[Observation]:
        """One :class:`~hair.types.Observation` per sample; the right hand is ``hand`` (a left-only
        recording's left hand too), the left is ``left_hand`` when both are there."""
        main = self.hands.get("right", self.hands.get("left"))
        left = self.hands.get("left") if "right" in self.hands else None
        out = []
        for i, t in enumerate(self.t.tolist()):
            head = _row(self.head, i)
            gaze = _row(self.forward, i) if head is not None else None
            if gaze is None or not np.linalg.norm(gaze) > 0:
                head = gaze = None
            out.append(Observation(t=t, hand=_row(main, i), head=head, gaze=gaze,
                                   left_hand=None if left is None else _row(left, i)))
        return out


def _row(a: np.ndarray | None, i: int) -> np.ndarray | None:
    if a is None or not np.isfinite(a[i]).all():
        return None
    return a[i]


def frame_change(motion: Motion, up: str = "z", scale: float = 1.0, unit: str = "") -> Motion:
    """The motion turned z-up and scaled to metres: ``up`` names the recording's up axis (``"z"``,
    ``"y"``: a y-up frame such as BVH's is rotated +90 degrees about x, so y -> z and z -> -y), ``scale``
    multiplies every position (0.001 for millimetres); ``unit`` says which unit that was (for messages)."""
    turns = {"z": np.eye(3), "y": np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])}
    if up not in turns:
        raise InvalidInputError(f"up must be one of {sorted(turns)}, got {up!r}")
    if not (np.isfinite(scale) and scale > 0):
        raise InvalidInputError(f"scale must be a positive number, got {scale!r}")
    rot = turns[up]

    def turn(a: np.ndarray | None, k: float) -> np.ndarray | None:
        return None if a is None else a @ rot.T * k

    return Motion(motion.source, motion.t, turn(motion.head, scale), turn(motion.forward, 1.0),
                  {h: turn(p, scale) for h, p in motion.hands.items()}, unit or motion.unit)


def resample(motion: Motion, rate: float | None) -> Motion:
    """The motion at ``rate`` Hz, as an HMD would deliver it (None: unchanged).

    Each new sample interpolates the two recorded samples around it linearly (the forward axis is
    renormalised); a segment counts as lost at a new sample when either of the two was lost, so a
    tracking gap is never bridged by interpolation.
    """
    if rate is None:
        return motion
    if not (np.isfinite(rate) and rate > 0):
        raise InvalidInputError(f"rate must be a positive number of Hz, got {rate!r}")
    t0, t1 = float(motion.t[0]), float(motion.t[-1])
    t = t0 + np.arange(int(np.floor((t1 - t0) * rate + 1e-9)) + 1) / rate
    hi = np.clip(np.searchsorted(motion.t, t, side="left"), 1, motion.t.size - 1)
    lo = hi - 1
    w = ((t - motion.t[lo]) / (motion.t[hi] - motion.t[lo]))[:, None]

    def at(a: np.ndarray | None, unit: bool = False) -> np.ndarray | None:
        if a is None:
            return None
        out = a[lo] * (1 - w) + a[hi] * w  # NaN wherever either neighbour is NaN
        if unit:
            norm = np.linalg.norm(out, axis=1, keepdims=True)
            out = np.where(norm > 0, out / np.where(norm > 0, norm, 1.0), np.nan)
        return out

    return Motion(motion.source, t, at(motion.head), at(motion.forward, unit=True),
                  {h: at(p) for h, p in motion.hands.items()}, motion.unit)
