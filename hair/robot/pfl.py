"""Power and force limiting (ISO/TS 15066, 5.5.5 and Annex A): how fast the arm may meet each body region.

A transient contact between the arm and a body region transfers the energy E = F^2 / (2 k) = mu v^2 / 2
(A.3.2), so the permissible relative speed is v = F / sqrt(mu k), with F the region's transient force
limit (twice its quasi-static limit, Table A.2), k its effective spring constant (Table A.3), and mu
the reduced mass (1/m_H + 1/m_R)^-1 of the region's effective mass m_H (Table A.3) and the arm's
effective mass m_R = M / 2 + m_L (A.6: M the total mass of the arm's moving parts, m_L the payload).
The head, face and neck may not be contacted at all: no speed is permissible there.

The safety layer's ``hybrid`` mode (:mod:`hair.robot.safety`) caps the arm's speed towards a body point
inside the protective separation distance at that point's region's speed, and stops where no contact is
permitted. Only the arm's own speed is capped: a worker moving into an arm is not the arm's to limit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hair.robot.worker import FOREARM_SAMPLES

__all__ = ["HAND", "HEAD", "JUDGED_APPROACH_M_S", "LOWER_ARM", "REGIONS", "BodyRegion", "effective_mass", "point_regions"]


@dataclass(frozen=True)
class BodyRegion:
    """One body region of ISO/TS 15066 Annex A.

    Attributes:
        name: The region.
        force_n: The quasi-static force limit F [N] (Table A.2); None: no contact permitted.
        spring_n_per_mm: The effective spring constant k [N/mm] (Table A.3).
        mass_kg: The region's effective mass m_H [kg] (Table A.3).
        transient_factor: The transient force limit over the quasi-static one (A.3.2: 2).
    """

    name: str
    force_n: float | None
    spring_n_per_mm: float
    mass_kg: float
    transient_factor: float = 2.0

    def reduced_mass(self, robot_kg: float) -> float:
        """mu = (1/m_H + 1/m_R)^-1 [kg]."""
        return 1.0 / (1.0 / self.mass_kg + 1.0 / robot_kg)

    def permissible_speed(self, robot_kg: float) -> float:
        """The permissible transient contact speed [m/s] against an arm of effective mass ``robot_kg``
        (0 where no contact is permitted)."""
        if self.force_n is None:
            return 0.0
        force = self.transient_factor * self.force_n
        return force / math.sqrt(self.reduced_mass(robot_kg) * self.spring_n_per_mm * 1e3)

    def energy(self, speed_m_s: float, robot_kg: float) -> float:
        """The energy a contact at ``speed_m_s`` transfers [J]: mu v^2 / 2."""
        return 0.5 * self.reduced_mass(robot_kg) * speed_m_s**2


JUDGED_APPROACH_M_S = 1e-3
"""The arm's approach towards a body point [m/s] above which the judge counts it as closing (a clamp)."""

HEAD = BodyRegion("head", None, 150.0, 4.4)
"""Skull, face and neck: no contact permitted (face 65 N, forehead 130 N quasi-static, but the standard
permits no transient contact with the head's regions)."""
HAND = BodyRegion("hand", 140.0, 75.0, 0.6)
LOWER_ARM = BodyRegion("lower arm", 160.0, 40.0, 2.0)
UPPER_ARM = BodyRegion("upper arm", 150.0, 30.0, 3.0)
CHEST = BodyRegion("chest", 140.0, 25.0, 40.0)
REGIONS = (HEAD, HAND, LOWER_ARM, UPPER_ARM, CHEST)
"""The regions the layer and the judge tell apart, indexed by :func:`point_regions`' codes."""


def effective_mass(model, payload_kg: float = 0.0) -> float:
    """m_R = M / 2 + m_L (ISO/TS 15066 A.6) [kg] from a Pinocchio model: M sums the inertias of the bodies
    its joints move (the fixed base is no moving part)."""
    moving = sum(float(model.inertias[j].mass) for j in range(1, model.njoints))
    return 0.5 * moving + payload_kg


_REGIONS_SEEN: dict[tuple[bytes, int, int], np.ndarray] = {}
"""point_regions' answers by layout of the points (the same few layouts come at every HMD sample)."""


def point_regions(part: np.ndarray, keypoints: int = 21, forearm: int = FOREARM_SAMPLES) -> np.ndarray:
    """Per body point of :class:`~hair.robot.worker.BodyPoints` (``part``: 0 head, 1 right, 2 left), its
    region's index into :data:`REGIONS`: the head's, a hand's first ``keypoints`` points (its tracked
    joints), the ``forearm`` points after them the lower arm's, and any after those (the upper arm, where
    the judge has the rig's) the upper arm's. The answer is shared: read it, do not write to it."""
    part = np.asarray(part, dtype=np.int64)
    key = (part.tobytes(), keypoints, forearm)
    hit = _REGIONS_SEEN.get(key)
    if hit is not None:
        return hit
    out = np.full(part.shape, REGIONS.index(LOWER_ARM), dtype=np.int64)
    idx = np.arange(part.size)
    starts = np.ones(part.size, dtype=bool)
    starts[1:] = part[1:] != part[:-1]
    run = idx - np.maximum.accumulate(np.where(starts, idx, 0))  # the position within its hand's block
    hand = part != 0
    out[part == 0] = REGIONS.index(HEAD)
    out[hand & (run < keypoints)] = REGIONS.index(HAND)
    out[hand & (run >= keypoints + forearm)] = REGIONS.index(UPPER_ARM)
    out.setflags(write=False)
    if len(_REGIONS_SEEN) > 64:
        _REGIONS_SEEN.clear()
    _REGIONS_SEEN[key] = out
    return out


class ContactLimits:
    """The ``hybrid`` mode's test of one arm against the body points inside the protective distance.

    Args:
        robot_kg: The arm's effective mass m_R [kg] (:func:`effective_mass`).
        surface_z: The height of the surface the arm stands on [m] (the table top).
        clamp_height_m: Points lower than this above it, with the arm above them, could be clamped.
        speed_floor_m_s: The least unscaled speed towards a point assumed (an arm at rest may set off).
    """

    def __init__(self, robot_kg: float, surface_z: float, clamp_height_m: float, speed_floor_m_s: float) -> None:
        self.robot_kg = robot_kg
        self.speed = np.array([r.permissible_speed(robot_kg) for r in REGIONS])
        self.surface_z, self.clamp_height_m, self.floor = surface_z, clamp_height_m, speed_floor_m_s

    def assess(self, d: np.ndarray, v_r: np.ndarray, sp: np.ndarray, arm: np.ndarray, body, scale: float,
               reaction: float, stop_time: float, constant: float, approach_m_s: float = 0.0,
               touching_m: float = 0.0) -> tuple[str, float]:
        """:meth:`check` for the layer's per-point terms (d, v_r, S_p, closest arm points) of ``body``
        (:class:`~hair.robot.worker.BodyPoints`), with T_r ``reaction``, T_s ``stop_time`` and C
        ``constant``: a point is closing when the arm, coming towards it faster than ``approach_m_s``,
        could close the gap by itself before it stops (d < v_r (T_r + T_s) + C). The layer counts any
        approach; the judge, which sees a sample before the layer has acted on it, 1 mm/s
        (:data:`JUDGED_APPROACH_M_S`), so that an approach the layer stops at its onset is not judged.
        A point nearer than ``touching_m`` is closing whatever the arm's speed towards it (the layer
        passes C while the arm moves): an arm setting off beside a forearm on the table passes along it
        first (no approach) and turns towards it a sample later, sooner than a look-ahead of one period
        sees (the attack_elbow scenario)."""
        closing = (v_r > approach_m_s) & (d < v_r * (reaction + stop_time) + constant)
        closing |= d < touching_m
        return self.check(body.points, point_regions(body.part), d - sp < 0.0, closing, v_r, arm, scale)

    @staticmethod
    def keep_head(d: np.ndarray, sp: np.ndarray, body, scale: float, rest: float, ahead_m: float) -> float:
        """The speed scale that keeps the head's margin ``ahead_m`` clear: S_p's arm terms (v_r T_r, S_s,
        v_h T_s: S_p less ``rest``, the head's S_p with the arm at rest) shrink about as the arm's speed."""
        head = np.flatnonzero(np.asarray(body.part) == 0)
        if not head.size:
            return 1.0
        k = head[int(np.argmin(d[head] - sp[head]))]
        if sp[k] - rest <= 1e-9:
            return 1.0
        return min(1.0, scale * max(float(d[k]) - ahead_m - rest, 0.0) / float(sp[k] - rest))

    def check(self, points: np.ndarray, regions: np.ndarray, inside: np.ndarray, closing: np.ndarray,
              v_r: np.ndarray, arm: np.ndarray, scale: float) -> tuple[str, float]:
        """For the body ``points`` (their ``regions``) of which ``inside`` lie within S_p and ``closing``
        are near enough for the arm alone to reach them before it stops (:meth:`assess`), with the
        arm moving towards each at ``v_r`` [m/s] under the speed ``scale`` and its closest points ``arm``:
        why no contact is permitted ("" if one is), and the largest speed scale that keeps the arm's speed
        towards every inside point within its region's permissible speed (1: all are)."""
        if not inside.any():
            return "", 1.0
        reg = regions[inside]
        if (reg == REGIONS.index(HEAD)).any():
            return "the head within S_p (no contact permitted)", 0.0
        pts, near = points[inside], arm[inside]
        low = closing[inside] & (pts[:, 2] - self.surface_z < self.clamp_height_m) & (near[:, 2] > pts[:, 2])
        if low.any():
            return f"the arm closing on a {REGIONS[int(reg[low][0])].name} it could clamp against the table", 0.0
        unscaled = np.maximum(v_r[inside] / max(scale, 1e-9), self.floor)
        return "", float(min(1.0, (self.speed[reg] / unscaled).min()))
