"""The HMD's sensors: HMD pose, gaze (the HMD's forward axis, as in the paper) and the 21 hand keypoints,
sampled at the HMD rate with Gaussian noise and tracking dropouts, all drawn from one seeded generator."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from hair.errors import InvalidInputError
from hair.human.hand import palm_point
from hair.sim.workcell import Workcell
from hair.types import HMD_RATE_HZ, Observation

__all__ = ["HmdSensors", "SensorConfig", "SensorSample"]


@dataclass(frozen=True)
class SensorConfig:
    """Rates and noise of the HMD's sensors.

    Attributes:
        rate_hz: HMD sample rate [Hz].
        hand_noise_m: Standard deviation of each keypoint coordinate [m].
        head_noise_m: Standard deviation of each HMD position coordinate [m].
        gaze_noise_rad: Standard deviation of the forward axis' direction [rad].
        dropout: Probability that a sample's hand tracking is lost, on top of scripted losses.
        gaze: Whether the estimator receives the HMD pose (False: head and gaze are None).
        hand_latency_s: The hand tracking's delay behind the head pose [s]: each sample's keypoints are
            where the hands were this long before (interpolated between the HMD's samples), as a real
            HMD's hand tracker lags its head tracking (about 45 ms, Abdlkarim et al. 2024: the latency
            the safety layer assumes, ``SafetyConfig.latency_s``); 0: none, the default, so the paper's
            scripted tests read as the paper does; the shared-bench and attack scenarios run with 45 ms.
    """

    rate_hz: float = HMD_RATE_HZ
    hand_noise_m: float = 0.001
    head_noise_m: float = 0.001
    gaze_noise_rad: float = 0.005
    dropout: float = 0.0
    gaze: bool = True
    hand_latency_s: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.rate_hz) and self.rate_hz > 0):
            raise InvalidInputError(f"rate_hz must be > 0, got {self.rate_hz}")
        for name in ("hand_noise_m", "head_noise_m", "gaze_noise_rad", "hand_latency_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise InvalidInputError(f"{name} must be finite and >= 0, got {value}")
        if not 0.0 <= self.dropout <= 1.0:
            raise InvalidInputError(f"dropout must be a probability in [0, 1], got {self.dropout}")


class SensorSample(NamedTuple):
    """What the HMD measured at one sample; ``keypoints``: the 21 joints by hand (``right``, and ``left``
    when the worker has one), None while that hand is not tracked."""

    t: float
    head: np.ndarray
    forward: np.ndarray
    keypoints: dict[str, np.ndarray | None]
    observation: Observation


class HmdSensors:
    """Reads the workcell the way an HMD would."""

    def __init__(self, config: SensorConfig, rng: np.random.Generator) -> None:
        self.config = config
        self._rng = rng
        self._past: list[tuple[float, dict[str, np.ndarray | None]]] = []  # the true hands of recent samples

    def _late(self, t: float, hands: dict[str, np.ndarray | None]) -> dict[str, np.ndarray | None]:
        """The hands' true keypoints (None: not tracked) ``hand_latency_s`` before ``t``, interpolated
        between the two samples around that time (before the first sample: the first)."""
        lag = self.config.hand_latency_s
        if lag <= 0.0:
            return hands
        past = self._past
        past.append((t, hands))
        when = t - lag
        while len(past) > 2 and past[1][0] <= when:
            past.pop(0)
        (t0, h0), (t1, h1) = past[0], past[min(1, len(past) - 1)]
        if when <= t0 or t1 <= t0:
            return h0
        w = min((when - t0) / (t1 - t0), 1.0)
        return {side: None if (h0[side] is None or h1.get(side) is None) else h0[side] + w * (h1[side] - h0[side])
                for side in h0}

    def read(self, t: float, cell: Workcell, tracked: Mapping[str, bool]) -> SensorSample:
        """One HMD sample of ``cell`` at time ``t``; ``tracked``: by hand, whether the script lets it be
        seen (a hand not named is not)."""
        cfg, rng = self.config, self._rng
        head, rot = cell.hmd_pose()
        # One draw per sample, the same count whether or not the hand is seen: the stream stays aligned.
        z = rng.standard_normal(68)
        u = rng.random()
        head = head + cfg.head_noise_m * z[:3]
        # Tilt the forward axis by a small random angle about the HMD's left and up axes.
        forward = rot[:, 0] + cfg.gaze_noise_rad * (z[3] * rot[:, 1] + z[4] * rot[:, 2])
        forward /= math.sqrt(forward @ forward)
        true = {"right": cell.keypoints() if tracked.get("right", False) else None}
        if cell.left_hand:
            true["left"] = cell.keypoints(left=True) if tracked.get("left", False) else None
        true = self._late(t, true)
        lost = true["right"] is None or u < cfg.dropout
        joints = {"right": None if lost else true["right"] + cfg.hand_noise_m * z[5:].reshape(21, 3)}
        if cell.left_hand:  # drawn after the right hand's, so a one-hand stream stays as it was
            zl, ul = rng.standard_normal(63), rng.random()
            seen = true["left"] is not None and ul >= cfg.dropout
            joints["left"] = true["left"] + cfg.hand_noise_m * zl.reshape(21, 3) if seen else None
        palm = {side: None if kp is None else palm_point(kp) for side, kp in joints.items()}
        obs = Observation(t, palm["right"], head if cfg.gaze else None, forward if cfg.gaze else None, joints["right"],
                          palm.get("left"), joints.get("left"))
        return SensorSample(t, head, forward, joints, obs)
