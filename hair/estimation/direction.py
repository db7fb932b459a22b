"""Direction evidence of the ``likelihood`` emission: how well the hand's displacement over the last
``dir_window`` seconds heads for each goal (``kappa_dir``, :class:`Trail`), and how well its displacement
from where the reach started does (``kappa_origin``, :class:`Origin`).

The paper's validation reads one step (from the previous update, ``min_step`` away); a real hand's steps
scatter by the tracker's noise and the hand's own tremor, while its displacement over a few tenths of a
second points where the reach goes. Evidence per update: kappa_dir (cos θ_j - 1), θ_j the angle between
that displacement and the direction from where the hand was then to goal j; nothing while the
displacement is shorter than ``dir_min_m`` (a resting or barely moving hand has no direction).
:func:`hair.estimation.compiled.direction` is the compiled form.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence

__all__ = ["Origin", "Trail"]

Point = tuple[float, float, float]


class Trail:
    """The hand's samples of the last ``window`` seconds: the newest, and as the oldest the latest one at
    least ``window`` old. A tracking loss empties it."""

    def __init__(self, window: float) -> None:
        self.window = window
        self._samples: deque[tuple[float, Point]] = deque()

    def clear(self) -> None:
        self._samples.clear()

    def oldest(self) -> tuple[float, Point]:
        """The oldest sample kept (time, point)."""
        return self._samples[0]

    def push(self, t: float, point: Point) -> None:
        samples = self._samples
        samples.append((t, point))
        while len(samples) > 1 and t - samples[1][0] >= self.window:
            samples.popleft()

    def evidence(self, hand: Point, goals: Sequence[Point], kappa: float, min_m: float, planar: bool,
                 extra: list[float] | None) -> list[float] | None:
        """``extra`` (per-goal log-evidence, or None) plus the direction evidence of ``hand``."""
        a = self._samples[0][1]
        dx, dy, dz = hand[0] - a[0], hand[1] - a[1], 0.0 if planar else hand[2] - a[2]
        length = math.sqrt(dx * dx + dy * dy + dz * dz)
        if length < min_m or length <= 1e-12:
            return extra
        out = list(extra) if extra is not None else [0.0] * len(goals)
        for j, (x, y, z) in enumerate(goals):
            gx, gy, gz = x - a[0], y - a[1], 0.0 if planar else z - a[2]
            n = math.sqrt(gx * gx + gy * gy + gz * gz)
            out[j] += kappa * ((dx * gx + dy * gy + dz * gz) / (length * n) - 1.0) if n > 1e-12 else 0.0
        return out


class Origin:
    """Where the reach started, and the evidence of the hand's displacement from there
    (``kappa_origin``). The origin is the hand's latest point while it moved slower than ``speed`` over
    the trail (a rest, or the turn of a movement); a reach from it is a line towards its goal.

    The snapshot S_j = max(kappa max(L - min_m, 0) (cos θ_j - 1), -cap), L the displacement and θ_j its
    angle to goal j seen from the origin, grows as the reach goes on; each motion update adds its change
    since the previous update, so the evidence a reach has brought sums to its current snapshot (the same
    displacement is never counted twice, and a path that turns back gives back what it took). ``cap``
    bounds what a goal far off the line can lose: a curved reach or the tracker's noise at the start
    cannot veto a goal. :func:`hair.estimation.compiled.origin_evidence` is the compiled form.
    """

    def __init__(self, kappa: float, speed: float, min_m: float, cap: float, planar: bool) -> None:
        self.kappa, self.speed, self.min_m, self.cap, self.planar = kappa, speed, min_m, cap, planar
        self._point: Point | None = None
        self._last: list[float] = []

    def follow(self, t: float, hand: Point, trail: Trail) -> bool:
        """Move the origin to ``hand`` if the hand is slower than ``speed`` over ``trail`` (or there is no
        origin yet); whether it moved (then the sample brings no origin evidence)."""
        t0, a = trail.oldest()
        span = t - t0
        if self._point is None or (span > 0 and math.dist(hand, a) < self.speed * span):
            self._point, self._last = hand, []
            return True
        return False

    def resize(self, keep: list[int], added: int) -> None:
        """The goals changed: keep the snapshot of the goals kept; an added goal starts from 0 (its whole
        snapshot comes with the next update)."""
        if self._last:
            self._last = [self._last[k] for k in keep] + [0.0] * added

    def evidence(self, hand: Point, goals: Sequence[Point], add: bool, extra: list[float] | None) -> list[float] | None:
        """``extra`` plus the change of the snapshot since the last call (left out unless ``add``, though
        the snapshot moves on)."""
        o = self._point
        ox, oy, oz = hand[0] - o[0], hand[1] - o[1], 0.0 if self.planar else hand[2] - o[2]
        length = math.sqrt(ox * ox + oy * oy + oz * oz)
        last = self._last or [0.0] * len(goals)
        snap = []
        for x, y, z in goals:
            gx, gy, gz = x - o[0], y - o[1], 0.0 if self.planar else z - o[2]
            n = math.sqrt(gx * gx + gy * gy + gz * gz)
            cos = (ox * gx + oy * gy + oz * gz) / (length * n) if (n > 1e-12 and length > 1e-12) else 1.0
            snap.append(max(self.kappa * max(length - self.min_m, 0.0) * (cos - 1.0), -self.cap))
        self._last = snap
        if not add:
            return extra
        out = list(extra) if extra is not None else [0.0] * len(goals)
        return [e + s - old for e, s, old in zip(out, snap, last)]
