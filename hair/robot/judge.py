"""The truth side of safety: a run's separation, violations and contacts judged from the simulator's true
poses, apart from the safety layer that acts on what the HMD measured.

The judge is a twin of the layer in mode ``off`` (no latency, no tracking error, the true arm base):
at every HMD sample it measures the exact margin between the true worker and the true arm, and calls a
*violation* a negative margin while the arm moves outside a protective stop (and, under ``hybrid``, only
where the arm's speed towards the body point exceeds its region's permissible contact speed, or the
point may not be contacted at all: :mod:`hair.robot.pfl`). At every contact MuJoCo reports it records
the body region, the arm's true speed towards it, whether that speed was permissible, and the energy it
implies; contacts are split into those with the arm moving and those with it at rest (a hand laid on a
parked arm is no hazard speed and separation monitoring can prevent). MuJoCo's worker has no head
geometry: a head contact is the judge's own, its head sphere (:data:`~hair.robot.worker.HEAD_RADIUS_M`
about the skull's centre) overlapping a link.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, NamedTuple

import numpy as np

from hair.robot.modes import SafetyMode
from hair.robot.pfl import JUDGED_APPROACH_M_S, REGIONS, point_regions
from hair.robot.planning import JointLimits, JointState
from hair.robot.safety import SafetyConfig, SafetyLayer
from hair.robot.worker import FOREARM_RADIUS_M, FOREARM_SAMPLES, UPPER_ARM_RADIUS_M, BodyPoints

__all__ = ["AT_REST_RAD_S", "Contact", "SafetyJudge", "Truth", "true_arms"]

AT_REST_RAD_S = 0.02  # the arm counts as at rest below this joint speed


class Truth(NamedTuple):
    """The judge's view at one HMD sample."""

    t: float
    least_d: float  # the least separation [m]
    margin: float  # the least margin d - S_p [m]: exact, or a bound >= 0 above the run's least margin so far
    unguarded: bool  # the arm moved outside a protective stop
    violation: bool


class Contact(NamedTuple):
    """One sample of a contact between the arm and the worker."""

    t: float
    region: str
    speed_m_s: float  # the arm's speed towards the body point [m/s]
    permissible_m_s: float
    energy_j: float
    moving: bool


class SafetyJudge:
    """Judges a run against the true poses; ``config`` is the layer's (its mode decides what a violation is)."""

    def __init__(self, config: SafetyConfig, limits: JointLimits, rate_hz: float, true_base: np.ndarray,
                 hands: tuple[str, ...]) -> None:
        self.mode = config.mode
        self.twin = SafetyLayer(dataclasses.replace(config, mode=SafetyMode.OFF), limits, rate_hz, true_base, hands)
        self.period = self.twin.period
        self.truth: list[Truth] = []
        self.contacts: list[Contact] = []
        self._least = self._least_moving = math.inf  # the least exact margins so far (all; arm moving)

    def judge(self, t: float, head: np.ndarray, forward: np.ndarray, hands: dict, q: np.ndarray, dq: np.ndarray,
              ref: JointState, next_ref_q: np.ndarray, braking: bool, arms: dict | None = None) -> Truth:
        """The exact margin at ``t`` from the true HMD pose, hands and arm state (q, dq), the plan's
        reference now and one period on, and whether a protective stop at its assumed limits is under way.
        ``arms`` (by hand, each with ``shoulder``, ``elbow`` and ``wrist`` [m]): the worker's true arms, whose
        forearms and upper arms the judge then measures instead of the layer's model of them."""
        twin = self.twin
        body, speed = twin.body(t, head, forward, hands)
        if arms:
            body, speed = true_arms(body, speed, [arms[side] for side in twin.hands])
        moving = float(np.abs(dq).max()) >= AT_REST_RAD_S
        unguarded = bool(moving and not braking)
        # The cheap bounds where they show a margin >= 0 that cannot lower a reported least margin (the
        # exact margin is at least the bound): the figures stay exact, the exact terms are computed less.
        least = self._least_moving if unguarded else self._least
        state, nxt, t_r = JointState(q, dq, ref.ddq), q + (next_ref_q - ref.q), twin.reaction - twin.config.latency_s
        sep = twin.separation(state, nxt, body, speed, reaction=t_r, tracking=0.0)
        if not sep.exact and sep.margin < least:
            sep = twin.separation(state, nxt, body, speed, reaction=t_r, tracking=0.0, exact=True)
        self._least = min(self._least, sep.margin)
        if unguarded:
            self._least_moving = min(self._least_moving, sep.margin)
        bad = unguarded and sep.margin < 0.0
        if bad and self.mode == SafetyMode.HYBRID:  # inside S_p, contact at a permissible speed is what PFL allows
            (d, v_r, sp, arm, _i), body = twin._last
            forbid, allowed = twin.contact.assess(d, v_r, sp, arm, body, 1.0, twin.reaction, sep.stop_time,
                                                  twin.config.constant_m, JUDGED_APPROACH_M_S)
            bad = bool(forbid) or allowed < 1.0
        truth = Truth(t, sep.least_d, sep.margin, unguarded, bool(bad))
        self.truth.append(truth)
        (d, v_r, _sp, _arm, _i), body = twin._last
        head = np.flatnonzero(np.asarray(body.part) == 0)
        if head.size and float(d[head].min()) < 0.0:  # the head sphere overlaps a link (the rig's skull: body_contact)
            k = int(head[np.argmin(d[head])])
            speed = float(v_r[k]) if moving else 0.0
            self.contacts.append(Contact(t, "head", speed, 0.0, REGIONS[0].energy(speed, twin.contact.robot_kg), moving))
        return truth

    def contact(self, t: float, moving: bool) -> Contact:
        """Record a contact MuJoCo reports at ``t``, at the body point nearest the arm in the last
        :meth:`judge`: its region, the arm's speed towards it, what is permissible there, the energy."""
        (d, v_r, _sp, _arm, _i), body = self.twin._last
        k = int(np.argmin(d))
        region = REGIONS[int(point_regions(body.part)[k])]
        robot_kg = self.twin.contact.robot_kg
        speed = float(v_r[k]) if moving else 0.0
        hit = Contact(t, region.name, speed, region.permissible_speed(robot_kg), region.energy(speed, robot_kg), moving)
        self.contacts.append(hit)
        return hit

    def body_contact(self, t: float, region: str, speed: float, moving: bool) -> Contact | None:
        """Record a contact of an arm link with the rig's own torso, shoulders, neck or head at ``t`` (its
        ``region``; ``speed`` the link's [m/s]), unless one with that region is recorded at ``t`` already
        (the head's sphere, :meth:`judge`)."""
        if any(c.t == t and c.region == region for c in self.contacts[-4:]):
            return None
        body = next(r for r in REGIONS if r.name == region)
        robot_kg = self.twin.contact.robot_kg
        speed = speed if moving else 0.0
        hit = Contact(t, region, speed, body.permissible_speed(robot_kg), body.energy(speed, robot_kg), moving)
        self.contacts.append(hit)
        return hit

    def violations(self) -> int:
        return sum(1 for x in self.truth if x.violation)

    def summary(self) -> dict[str, Any]:
        """The judge's measures of the run."""
        truth, contacts, period = self.truth, self.contacts, self.period
        free = [x.margin for x in truth if x.unguarded]
        bad = [x.t for x in truth if x.violation]
        moving = [c for c in contacts if c.moving]
        return {
            "least_true_margin_m": round(min(x.margin for x in truth), 4) if truth else None,
            "least_moving_margin_m": round(min(free), 4) if free else None,
            "least_separation_m": round(min(x.least_d for x in truth), 4) if truth else None,
            "violations": len(bad),
            "first_violation_s": bad[0] if bad else None,
            "contacts": _episodes([c.t for c in contacts], period),
            "contacts_arm_moving": _episodes([c.t for c in moving], period),
            "contact_time_s": round(len(contacts) * period, 4),
            "contact_time_arm_moving_s": round(len(moving) * period, 4),
            # Episodes, as "contacts" counts them (samples of one contact are one): a count of samples here
            # read as more contacts above the permissible speed than contacts.
            "contacts_above_permissible": _episodes([c.t for c in moving if c.speed_m_s > c.permissible_m_s], period),
            "head_contacts": _episodes([c.t for c in contacts if c.region == "head"], period),
            "max_contact_speed_m_s": round(max(c.speed_m_s for c in moving), 4) if moving else None,
            "max_contact_energy_j": round(max(c.energy_j for c in moving), 4) if moving else None,
        }


def _episodes(times: list[float], period: float) -> int:
    """Contact samples grouped into episodes (a gap of more than 1.5 periods starts a new one)."""
    return sum(1 for k, t in enumerate(times) if k == 0 or t - times[k - 1] > 1.5 * period)


_ALONG = np.linspace(0.0, 1.0, FOREARM_SAMPLES)[:, None]


def true_arms(body: BodyPoints, speed: np.ndarray, arms: list) -> tuple[BodyPoints, np.ndarray]:
    """``body`` (the head, then per hand its keypoints and its model forearm) with each hand's forearm
    taken from its true arm (wrist to elbow) and its upper arm (elbow to shoulder) added after it, sampled
    as the layer samples a forearm (spheres that hold the capsule between them); the new points move as
    their hand's keypoints do."""
    per, n, k = 21 + FOREARM_SAMPLES, 21 + 2 * FOREARM_SAMPLES, FOREARM_SAMPLES
    size = 1 + len(arms) * n
    pts, rad = np.empty((size, 3)), np.empty(size)
    part, spd = np.empty(size, dtype=body.part.dtype), np.empty(size, dtype=speed.dtype)
    pts[0], rad[0], part[0], spd[0] = body.points[0], body.radius[0], body.part[0], speed[0]
    for h, arm in enumerate(arms):
        a, o = 1 + h * per, 1 + h * n
        pts[o:o + 21], rad[o:o + 21] = body.points[a:a + 21], body.radius[a:a + 21]
        for s, (start, end, r) in enumerate(((arm.wrist, arm.elbow, FOREARM_RADIUS_M),
                                             (arm.elbow, arm.shoulder, UPPER_ARM_RADIUS_M))):
            diff = end - start
            at = o + 21 + s * k
            pts[at:at + k] = start + _ALONG * diff
            rad[at:at + k] = math.hypot(r, 0.5 * math.sqrt(diff @ diff) / (k - 1))
        part[o:o + n], spd[o:o + n] = body.part[a], speed[a]
    return BodyPoints(pts, rad, part), spd
