"""The human model: how a worker's hand and head move in a reach, measured on real people.

One model serves the reach suite (:mod:`hair.bench.reaches`) and the workcell's scripted worker
(:class:`hair.sim.script.Script`). Two are named:

- ``measured`` (the default): every distribution from the Vicon recordings of
  shared/data/human-robot-animations (95 labelled reaches of both hands, the head as the HMD, measured by
  ``tools/measure_human.py`` with :mod:`hair.bench.motion_stats` into docs/human_model.json; the quantiles
  below are copied from there and a test checks the suite reproduces them), and the HMD hand tracker's
  error and latency from a publication where the recordings (a Vicon system, not an HMD) cannot say;
- ``ideal``: the model the earlier figures were made with: the hand ends exactly on the goal point on one
  minimum-jerk movement, the head turns to point at the goal (2 degrees of noise) 0.2-0.4 s before the
  hand sets off, the tracker is exact and immediate.

Numpy only: no simulator, so the estimator's benchmark never needs MuJoCo.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hair.errors import UnknownNameError

__all__ = ["HUMANS", "IDEAL", "MEASURED", "POINT_SIGMA_DEG", "HumanModel", "Quantiles", "resolve_human"]

POINT_SIGMA_DEG = 4.8
"""The spread of real pointing about the eye-fingertip ray [deg], as a Rayleigh scale: the measured median
5.6 / 1.177 over 1,754 real pointing movements (its p90, 10.3, is near the measured 12.2; docs/robot.md).
The scripted worker points with it."""

Quantiles = tuple[float, float, float, float, float]
"""A distribution by its 10th, 25th, 50th, 75th and 90th percentiles (:data:`hair.bench.motion_stats.QUANTILES`)."""

_PROBS = np.array([0.0, 0.1, 0.25, 0.5, 0.75, 0.9, 1.0])


def sample(q: Quantiles, rng: np.random.Generator, low: float = -math.inf, high: float = math.inf) -> float:
    """A draw from the distribution with quantiles ``q`` (piecewise-linear inverse CDF; the tails beyond
    the 10th and 90th percentiles extend the neighbouring slope), clipped to [low, high]."""
    q10, q25, _, q75, q90 = q
    lo = q10 - (q25 - q10) * 0.1 / 0.15
    hi = q90 + (q90 - q75) * 0.1 / 0.15
    return float(np.clip(np.interp(rng.random(), _PROBS, [lo, *q, hi]), low, high))


@dataclass(frozen=True)
class HumanModel:
    """How a worker reaches. A None distribution is the ideal behaviour.

    Attributes:
        name: What the model is called (``--human NAME``).
        rest_offset_m: The hand's distance from the goal point where it comes to rest [m] (None: on it).
        rest_drop_m: How far below the goal point it rests [m] (negative: above).
        duration_s: A reach's duration [s] (None: the reach suite's condition decides).
        peak_ratio: Peak over mean speed (None: 1.875, minimum jerk); lower values blend the minimum-jerk
            profile with a constant-speed one, as real reaches from and to a grasp are flatter.
        submovement_share: The share of reaches ending in a second, corrective movement.
        head_arrival_deg: The HMD's forward axis off the goal as the hand arrives [deg] (None: 0).
        head_turned_share: The share of reaches whose head turns towards the goal during the reach (the
            others already point where they will point).
        head_turned_deg: How far a head that turns turns towards the goal [deg] (None: from straight
            ahead at the table).
        head_lead_s: How long before the hand arrives the head has made half of its turn [s] (None: the
            ideal turn, ``gaze_lead`` before the hand sets off).
        head_noise_rad: Per-sample noise of the HMD's forward axis [rad per component].
        hand_bias_m: A constant error of the tracked hand point per reach [m, per coordinate, 1 sigma].
        hand_latency_s: The hand tracker's delay behind the HMD pose [s].
        loss_share: The share of reaches in which hand tracking is lost once, for ``loss_s`` [s] (a range).
    """

    name: str
    rest_offset_m: Quantiles | None = None
    rest_drop_m: Quantiles | None = None
    duration_s: Quantiles | None = None
    peak_ratio: Quantiles | None = None
    submovement_share: float = 0.0
    head_arrival_deg: Quantiles | None = None
    head_turned_share: float = 1.0
    head_turned_deg: Quantiles | None = None
    head_lead_s: Quantiles | None = None
    head_noise_rad: float = 0.03
    hand_bias_m: float = 0.0
    hand_latency_s: float = 0.0
    loss_share: float = 0.0
    loss_s: tuple[float, float] = (0.1, 0.3)

    @property
    def ideal(self) -> bool:
        return self.rest_offset_m is None and self.head_arrival_deg is None

    def rest_offset(self, rng: np.random.Generator) -> np.ndarray:
        """Where the hand comes to rest relative to the goal point [m]: a distance from ``rest_offset_m``
        in a random horizontal direction, lowered by ``rest_drop_m``."""
        if self.rest_offset_m is None:
            return np.zeros(3)
        radius = sample(self.rest_offset_m, rng, 0.0)
        drop = sample(self.rest_drop_m, rng, -radius, radius) if self.rest_drop_m else 0.0
        horizontal = math.sqrt(max(radius ** 2 - drop ** 2, 0.0))
        phi = rng.uniform(0.0, 2 * math.pi)
        return np.array([horizontal * math.cos(phi), horizontal * math.sin(phi), -drop])

    def head_aim(self, direction: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """The unit direction the head ends up pointing, ``head_arrival_deg`` off ``direction`` about a
        random axis across it."""
        d = np.asarray(direction, float) / np.linalg.norm(direction)
        if self.head_arrival_deg is None:
            return d
        angle = math.radians(sample(self.head_arrival_deg, rng, 0.0, 89.0))
        across = np.cross(d, [0.0, 0.0, 1.0] if abs(d[2]) < 0.9 else [1.0, 0.0, 0.0])
        across /= np.linalg.norm(across)
        other = np.cross(d, across)
        phi = rng.uniform(0.0, 2 * math.pi)
        axis = math.cos(phi) * across + math.sin(phi) * other
        return math.cos(angle) * d + math.sin(angle) * axis

    def head_start(self, aim: np.ndarray, goal_dir: np.ndarray, ahead: np.ndarray,
                   rng: np.random.Generator) -> np.ndarray:
        """Where a head that turns points before its turn: ``head_turned_deg`` farther from the goal than
        ``aim``, in the plane of ``aim`` and the goal direction (``ahead`` without the distribution)."""
        if self.head_turned_deg is None:
            return np.asarray(ahead, float) / np.linalg.norm(ahead)
        g = np.asarray(goal_dir, float) / np.linalg.norm(goal_dir)
        away = aim - (aim @ g) * g
        if np.linalg.norm(away) < 1e-6:  # aiming at the goal: turn from a random side
            away = np.cross(g, [0.0, 0.0, 1.0])
        away /= np.linalg.norm(away)
        off = math.acos(float(np.clip(aim @ g, -1.0, 1.0))) + math.radians(sample(self.head_turned_deg, rng, 0.0))
        off = min(off, math.radians(120.0))
        return math.cos(off) * g + math.sin(off) * away

    def speed_blend(self, rng: np.random.Generator) -> float:
        """The weight of the minimum-jerk profile against a constant-speed one (1: minimum jerk), so that
        the reach's peak-over-mean speed is a draw of ``peak_ratio``."""
        if self.peak_ratio is None:
            return 1.0
        return float(np.clip((sample(self.peak_ratio, rng) - 1.0) / 0.875, 0.0, 1.0))


IDEAL = HumanModel("ideal")

MEASURED = HumanModel(
    "measured",
    # docs/human_model.json (tools/measure_human.py): 95 Vicon reaches, both hands.
    rest_offset_m=(0.0124, 0.022, 0.0461, 0.0638, 0.073),
    rest_drop_m=(-0.029, -0.0127, -0.0036, 0.0036, 0.0119),
    duration_s=(0.4333, 0.6167, 1.3333, 2.45, 3.1667),
    peak_ratio=(1.2331, 1.3355, 1.5033, 1.875, 2.4925),
    submovement_share=0.2211,
    head_arrival_deg=(18.1355, 27.7804, 36.4006, 44.9434, 49.6673),
    head_turned_share=0.3368,
    head_turned_deg=(14.95, 16.57, 30.44, 52.36, 55.22),
    head_lead_s=(0.6233, 1.0917, 1.4167, 1.9083, 2.2533),
    # Meta Quest 2 hand tracking against motion capture (Abdlkarim et al., "A methodological framework to
    # assess the accuracy of virtual reality hand-tracking systems", Behavior Research Methods, 2024): a
    # positional error of about 1 cm and a delay of about 45 ms. The loss share is assumed, not measured
    # (a hand that leaves the HMD cameras' view is lost; the Vicon recordings lose a marker far less often).
    hand_bias_m=0.006,
    hand_latency_s=0.045,
    loss_share=0.1,
)

HUMANS: dict[str, HumanModel] = {"measured": MEASURED, "ideal": IDEAL}
"""The named human models (``--human NAME``)."""


def resolve_human(name: str | HumanModel) -> HumanModel:
    """A human model by name (or the model itself)."""
    if isinstance(name, HumanModel):
        return name
    if name not in HUMANS:
        raise UnknownNameError(f"unknown human model {name!r}; models: {sorted(HUMANS)}")
    return HUMANS[name]
