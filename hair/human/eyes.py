"""Where a worker's eyes look during a reach, as an HMD's eye tracker reports it: a model from published
figures, for measuring what eye gaze buys the estimator over the head's forward axis.

- **Lead**: in object manipulation the eyes go to the target with a saccade at about the hand's
  movement onset and fixate it until the hand arrives (Johansson, Westling, Bäckström & Flanagan 2001,
  J. Neurosci. 21: gaze reaches each landmark before the hand does; Land & Hayhoe 2001, Vision Res. 41:
  the eyes lead the hands by about half a second in everyday tasks). The saccade starts ``lead_s``
  before the hand sets off (quantiles; negative: after it).
- **Saccade**: 30-60 ms for the 10-40 degree shifts of a table-top reach (the main sequence, about
  20 ms + 2 ms per degree).
- **Fixation error**: a constant offset per fixation (the tracker's calibration: about 1.5 degrees for
  HoloLens 2-class trackers, Kapp et al. 2021, Sensors 21) and per-sample jitter (0.3 degrees).
- **Blinks**: about 15 per minute, 100-300 ms each, reported as no gaze (the tracker loses the pupil).

Before the saccade the eyes fixate where the hand sets off (the rest point). Numpy only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hair.human.model import Quantiles, sample

__all__ = ["EYES", "EyeModel"]


@dataclass(frozen=True)
class EyeModel:
    """How the eyes move in a reach; see the module's sources."""

    lead_s: Quantiles = (-0.05, 0.0, 0.05, 0.12, 0.2)
    deg_per_s_saccade: float = 500.0  # the main sequence's slope, beyond its 20 ms base
    fixation_error_deg: float = 1.5  # per axis, 1 sigma, constant over a fixation
    jitter_deg: float = 0.3  # per axis and sample, 1 sigma
    blinks_per_s: float = 0.25
    blink_s: tuple[float, float] = (0.1, 0.3)

    def gaze(self, t: np.ndarray, origin: np.ndarray, start: np.ndarray, target: np.ndarray, onset: float,
             rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Eye-gaze directions (n, 3) from ``origin`` at times ``t`` of a reach from ``start`` to ``target``
        whose hand sets off at ``onset`` [s], and per sample whether the tracker reports one (blinks)."""
        first, second = (_unit(p - origin) for p in (start, target))
        amplitude = math.degrees(math.acos(float(np.clip(first @ second, -1.0, 1.0))))
        t0 = onset - sample(self.lead_s, rng)
        duration = 0.02 + amplitude / self.deg_per_s_saccade
        w = np.clip((t - t0) / duration, 0.0, 1.0)[:, None]
        w = w * w * (3.0 - 2.0 * w)  # a saccade's smooth ramp
        aim = [_turned(d, self.fixation_error_deg, rng) for d in (first, second)]
        out = (1.0 - w) * aim[0] + w * aim[1]
        out += rng.normal(0.0, math.radians(self.jitter_deg), out.shape)
        out /= np.linalg.norm(out, axis=1, keepdims=True)
        seen = np.ones(t.size, dtype=bool)
        span = float(t[-1] - t[0]) if t.size else 0.0
        for _ in range(rng.poisson(self.blinks_per_s * span)):
            at, length = rng.uniform(t[0], t[-1]), rng.uniform(*self.blink_s)
            seen &= ~((t >= at) & (t < at + length))
        return out, seen


def _unit(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, float)
    return v / (np.linalg.norm(v) or 1.0)


def _turned(direction: np.ndarray, sigma_deg: float, rng: np.random.Generator) -> np.ndarray:
    """``direction`` turned by a normal angle of ``sigma_deg`` about each of two axes across it."""
    side = np.cross(direction, [0.0, 0.0, 1.0])
    side = side / (np.linalg.norm(side) or 1.0)
    up = np.cross(side, direction)
    a, b = np.radians(rng.normal(0.0, sigma_deg, 2))
    return _unit(direction + math.tan(a) * side + math.tan(b) * up)


EYES = EyeModel()
"""The model's defaults, from the sources above."""
