"""Speed and separation monitoring (ISO/TS 15066, 5.5.4) between the supervisor and the arm.

At every HMD sample the layer measures the separation d between the worker (both hands' keypoints,
the inferred forearms, the head: :mod:`hair.robot.worker`) and the arm (its link capsules:
:mod:`hair.robot.capsules`), and the protective separation distance of ISO/TS 15066 (5.5.4.2.3)::

    S_p = v_h (T_r + T_s) + v_r T_r + S_s + C + Z_d + Z_r

- v_h: the worker's speed towards the arm: 2.0 m/s for hands and forearms, 1.6 m/s for the body
  (ISO 13855);
- v_r: the arm's speed towards the worker at its closest point (over the next HMD period, as planned);
- T_s, S_s: time and distance of the jerk-limited stop from the arm's current state (Ruckig);
- T_r: the reaction time: the controller's, the HMD's sample period and its latency;
- C: intrusion (the body beyond the tracked points); Z_d: tracking uncertainty; Z_r: the arm's.

Each body point has its own v_h and d, so the margin is ``min(d_i - S_p_i)``. Modes:

- ``stop``: a protective stop while the margin is negative; the arm resumes after the margin has been
  at least ``resume_margin_m`` for ``release_s``;
- ``scale``: the arm's velocity limits are scaled down to the speed the closed-form SSM bound allows
  (v = sqrt(v_h^2 + (a T_r)^2 - 2 a C' + 2 a d) - (a T_r + v_h), as in CNR-STIIMA's ssm_safety) and
  the remaining motion re-planned (Ruckig); a protective stop when the margin is negative or no
  speed above ``min_scale`` is safe;
- ``hybrid``: ``scale`` where the separation allows it; inside S_p, power and force limiting
  (:mod:`hair.robot.pfl`: the arm's speed capped per body region; a stop for the head or a clamp);
- ``off``: measure only (the unsafe reference).

A hand that is not tracked is not absent: for t seconds unseen it may be anywhere within v_h t of
where it was last seen, and never further than an arm's length from its shoulder; never seen, it is
anywhere within that arm's length. The layer never reads the intention estimate. Numpy, Pinocchio
and Ruckig only, no MuJoCo: it runs beside a real controller as well.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np

from hair.errors import InvalidInputError
from hair.robot.arm_bounds import arm_bounds as _bounds
from hair.robot.arm_bounds import stop_path as _path
from hair.robot.capsules import ArmCapsules
from hair.robot.modes import SafetyMode
from hair.robot.pfl import ContactLimits, effective_mass
from hair.robot.planning import JointLimits, JointState, StopPredictor
from hair.robot.safety_config import AS_THE_PAPER, MODES, SafetyConfig
from hair.robot.worker import FOREARM_M, FOREARM_RADIUS_M, PARTS, UPPER_ARM_M, BodyPoints, _body, shoulder

__all__ = ["AS_THE_PAPER", "MODES", "SafetyConfig", "SafetyLayer", "SafetyTick", "Separation"]

HAND_LENGTH_M = 0.20
"""Wrist to fingertip, with margin [m]: with the arm's two links, how far a hand reaches from its shoulder."""
_REACH_M = UPPER_ARM_M + FOREARM_M + HAND_LENGTH_M + FOREARM_RADIUS_M
MOVING_RAD_S = 1e-4  # below this joint speed (and no planned motion) the arm is at rest


class Separation(NamedTuple):
    """The separation at one instant, at the body point with the least margin."""

    d: float  # separation [m] (surface to surface; negative: overlapping)
    protective: float  # S_p [m]
    margin: float  # d - S_p [m]
    human_point: np.ndarray  # the body point [m]
    arm_point: np.ndarray  # the closest point on the arm's capsule axis [m]
    part: str  # "right", "left" or "head"
    v_r: float  # the arm's speed towards the worker there [m/s]
    stop_distance: float  # S_s [m]
    stop_time: float  # T_s [s]
    least_d: float  # the least separation over all body points [m] (may be another point's)
    exact: bool = True  # False: v_r and S_s are the cheap upper bounds (enough to show the margin holds)


class SafetyTick(NamedTuple):
    """The layer's view and decision at one HMD sample. ``action``: ``stop``, ``resume``, ``scale`` or None."""

    t: float
    separation: Separation
    scale: float
    stopped: bool
    action: str | None
    reason: str = ""


@numba.njit(cache=True)
def _margins(points, radius, speed, a, b, cap_r, a1, b1, period, t_r, t_s, s_s, v_bound, const, exact,
             slower, span, stale):
    """Per body point: the surface distance d to the nearest capsule, the arm's speed v_r towards the
    point there, and S_p. v_h is the point's ``speed``, except that where the worker's approach v_h (T_r +
    T_s) exceeds ``span`` and ``slower`` is less, it uses ``slower`` but stays >= ``span`` (ISO 13855's 2.0 /
    1.6 m/s rule, on the approach term alone; the arm's terms add to it), and ``stale`` of T_r, the
    tracking's latency, always counts at the point's full speed (a position that old may be that far off).
    With ``exact`` False, v_r is ``v_bound`` (a bound); else the closest point's velocity over the next
    period from the ends a1, b1 then. Returns d, v_r, S_p (each (N,)), the closest arm points (N, 3)."""
    n, k = points.shape[0], a.shape[0]
    d = np.empty(n)
    v_r = np.empty(n)
    sp = np.empty(n)
    arm = np.empty((n, 3))
    for i in range(n):
        best, best_u, best_k = 1e300, 0.0, 0
        px, py, pz = points[i, 0], points[i, 1], points[i, 2]
        for j in range(k):
            sx, sy, sz = b[j, 0] - a[j, 0], b[j, 1] - a[j, 1], b[j, 2] - a[j, 2]
            wx, wy, wz = px - a[j, 0], py - a[j, 1], pz - a[j, 2]
            ss = sx * sx + sy * sy + sz * sz
            u = (wx * sx + wy * sy + wz * sz) / ss if ss > 1e-12 else 0.0
            u = min(max(u, 0.0), 1.0)
            dx, dy, dz = wx - u * sx, wy - u * sy, wz - u * sz
            dist = math.sqrt(dx * dx + dy * dy + dz * dz) - cap_r[j]
            if dist < best:
                best, best_u, best_k = dist, u, j
        j = best_k
        for m in range(3):
            arm[i, m] = a[j, m] + best_u * (b[j, m] - a[j, m])
        d[i] = best - radius[i]
        if exact:
            tx, ty, tz = px - arm[i, 0], py - arm[i, 1], pz - arm[i, 2]
            vx = ((1 - best_u) * (a1[j, 0] - a[j, 0]) + best_u * (b1[j, 0] - b[j, 0])) / period
            vy = ((1 - best_u) * (a1[j, 1] - a[j, 1]) + best_u * (b1[j, 1] - b[j, 1])) / period
            vz = ((1 - best_u) * (a1[j, 2] - a[j, 2]) + best_u * (b1[j, 2] - b[j, 2])) / period
            norm = math.sqrt(tx * tx + ty * ty + tz * tz)
            if norm > 1e-9:
                v_r[i] = max((vx * tx + vy * ty + vz * tz) / norm, 0.0)
            else:
                v_r[i] = math.sqrt(vx * vx + vy * vy + vz * vz)
        else:
            v_r[i] = v_bound
        # ISO 13855's rule on the worker's own approach S_h = v_h (T_r + T_s): above ``span`` with 2.0 m/s,
        # 1.6 m/s may be used, but S_h not below ``span``; the arm's terms always add to it (floored as a
        # whole, S_p held at 0.5 m swallowed T_r's latency: an attack darting in at 2 m/s broke the margin).
        # ``stale`` of T_r is the tracking's latency: the point is already that old when seen, so the
        # worker may have come v_h x stale nearer at full speed, whatever the rule allows for the approach.
        s_h = speed[i] * (t_r - stale + t_s)
        if s_h > span and slower < speed[i]:
            s_h = max(slower * (t_r - stale + t_s), span)
        sp[i] = s_h + speed[i] * stale + v_r[i] * t_r + s_s + const
    return d, v_r, sp, arm, int(np.argmin(d - sp))


_ISO_SPAN = 0.5
"""ISO 13855: a separation computed with 2.0 m/s that comes out above 0.5 m may use 1.6 m/s, not below 0.5 m."""


def _speed(sep: Separation, config: SafetyConfig) -> float:
    """v_h of the body part at the least margin."""
    return config.body_speed_m_s if sep.part == "head" else config.hand_speed_m_s


class SafetyLayer:
    """Speed and separation monitoring of one arm against one worker.

    Args:
        config: Mode and S_p terms.
        limits: The arm's joint limits (its protective stops keep the velocity limit and brake with
            the config's ``stop_acceleration`` and ``stop_jerk``: :attr:`stop_limits`).
        rate_hz: The HMD's sample rate [Hz].
        T_world_base: The arm base's pose (4x4).
        hands: The worker's hands the layer guards ("right", "left").
    """

    def __init__(self, config: SafetyConfig, limits: JointLimits, rate_hz: float,
                 T_world_base: np.ndarray | None = None, hands: tuple[str, ...] = ("right", "left")) -> None:
        if not (isinstance(rate_hz, (int, float)) and math.isfinite(rate_hz) and rate_hz > 0):
            raise InvalidInputError(f"rate_hz must be > 0, got {rate_hz!r}")
        unknown = [h for h in hands if h not in ("right", "left")]
        if unknown or not hands:
            raise InvalidInputError(f"hands must be some of ['right', 'left'], got {list(hands)!r}")
        self.config = config
        self.limits = limits
        self.stop_limits = JointLimits(limits.velocity, config.stop_acceleration, config.stop_jerk)
        self.period = 1.0 / float(rate_hz)
        self.reaction = config.reaction_s + self.period + config.latency_s  # T_r
        self.hands = tuple(hands)
        self.capsules = ArmCapsules(T_world_base)
        self._stopper = StopPredictor(self.stop_limits)
        self._lever = self._levers()
        base_z = 0.0 if T_world_base is None else float(np.asarray(T_world_base)[2, 3])
        self.contact = ContactLimits(effective_mass(self.capsules.model, config.payload_kg), base_z,
                                     config.clamp_height_m, config.speed_floor_m_s)
        self._last: tuple | None = None  # the last separation's per-point terms and body (``hybrid``)
        self._seen: dict[str, tuple[float, np.ndarray, np.ndarray]] = {}  # side -> (t, points, radii) last seen
        self._all_lefts = np.array([s == "left" for s in self.hands], dtype=np.bool_)  # per guarded hand
        self._cache: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}
        self.scale = 1.0
        self.stopped = False
        self._clear_since: float | None = None

    # -- geometry --------------------------------------------------------------------------------
    def _levers(self) -> np.ndarray:
        """Per joint, an upper bound of any arm point's distance from its axis [m], whatever q: the chain's
        link offsets beyond it plus the farthest capsule end and radius (the triangle inequality)."""
        model = self.capsules.model
        offsets = [float(np.linalg.norm(model.jointPlacements[j].translation)) for j in range(1, model.njoints)]
        local = self.capsules._local[:, :3, :]  # (K, 3, 2)
        reach = np.linalg.norm(local, axis=1).max(axis=1) + self.capsules.radii
        levers = []
        for j in range(1, model.njoints):
            beyond = self.capsules.joints >= j
            levers.append(sum(offsets[j:]) + float(reach[beyond].max()))
        return np.array(levers)

    def _ends(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The capsules' ends at q; the last few kept (the arm at rest, and the next sample's q that
        becomes the current one)."""
        key = q.tobytes()
        hit = self._cache.get(key)
        if hit is None:
            hit = self.capsules.ends(q)
            if len(self._cache) > 4:
                self._cache.clear()
            self._cache[key] = hit
        return hit

    def body(self, t: float, head, forward, hands: dict[str, np.ndarray | None]) -> tuple[BodyPoints, np.ndarray]:
        """The guarded body points at ``t`` from the HMD pose and the hands' keypoints (None: not tracked
        now), and each point's v_h [m/s]. An untracked hand is its last seen points grown by v_h times
        the time unseen, or (never seen, or grown past it) a sphere of an arm's length about its shoulder."""
        head, forward = np.asarray(head, float), np.asarray(forward, float)
        cfg = self.config
        seen = [side for side in self.hands if hands.get(side) is not None]
        kps = np.empty((len(seen), 21, 3))
        for k, side in enumerate(seen):
            kp = np.asarray(hands[side], float)
            if kp.shape != (21, 3):
                raise InvalidInputError(f"the {side} hand's keypoints must be 21 finite 3-D points, got shape {kp.shape}")
            kps[k] = kp
        if head.shape != (3,) or forward.shape != (3,):
            raise InvalidInputError(f"the HMD pose must be two finite 3-vectors, got {head!r}, {forward!r}")
        pts, rad, part, finite = _body(head, forward, kps, self._all_lefts if len(seen) == len(self.hands)
                                       else np.array([s == "left" for s in seen], dtype=np.bool_), cfg.elbow_slack_m)
        if not finite:
            bad = "the HMD pose" if not np.isfinite([*head, *forward]).all() else \
                next(f"the {s} hand's keypoints" for k, s in enumerate(seen) if not np.isfinite(kps[k]).all())
            raise InvalidInputError(f"{bad} must be finite, got {head!r}, {forward!r}" if bad == "the HMD pose"
                                    else f"{bad} must be 21 finite 3-D points")
        body = BodyPoints(pts, rad, part)
        per = len(rad) // max(len(seen), 1) if seen else 0
        for k, side in enumerate(seen):
            self._seen[side] = (t, pts[1 + k * per:1 + (k + 1) * per], rad[1 + k * per:1 + (k + 1) * per])
        if len(seen) < len(self.hands):
            pts, rad, part = [body.points], [body.radius], [body.part]
            for side in self.hands:
                if side in seen:
                    continue
                last = self._seen.get(side)
                grow = math.inf if last is None else cfg.hand_speed_m_s * max(t - last[0], 0.0)
                arm = shoulder(head, forward, side)
                # The arm's reach about the shoulder, once the grown spheres hold all of it and it holds the
                # hand where last seen (so losing a hand never makes the layer less cautious than seeing it;
                # a hand seen beyond the body model's reach keeps growing instead).
                far = float(np.sqrt(((last[1] - arm) ** 2).sum(axis=1)).max()) if last is not None else 0.0
                if last is None or (grow >= far + _REACH_M and far + float(last[2].max()) <= _REACH_M):
                    p, r = arm[None], np.array([_REACH_M])
                else:
                    p, r = last[1], last[2] + grow
                pts.append(p)
                rad.append(r)
                part.append(np.full(len(r), PARTS.index(side)))
            body = BodyPoints(np.concatenate(pts), np.concatenate(rad), np.concatenate(part))
        speed = np.where(body.part == 0, cfg.body_speed_m_s, cfg.hand_speed_m_s)
        return body, speed

    # -- the measure -----------------------------------------------------------------------------
    def separation(self, state: JointState, next_q, body: BodyPoints, speed: np.ndarray,
                   reaction: float | None = None, tracking: float | None = None, exact: bool = False) -> Separation:
        """d, S_p and the margin for the arm at ``state`` (reference q, dq, ddq) that will be at
        ``next_q`` one HMD period later, and the worker's ``body`` with per-point speeds ``speed``.
        ``reaction``, ``tracking``: T_r and Z_d if not the layer's (the evaluation against true poses
        has no latency and no tracking error); ``exact``: never stop at the cheap bounds (the judge)."""
        cfg = self.config
        t_r = self.reaction if reaction is None else reaction
        stale = cfg.latency_s if reaction is None else 0.0  # the judge's true poses are not late
        const = cfg.constant_m - (0.0 if tracking is None else cfg.tracking_m - tracking)
        slower = cfg.body_speed_m_s if cfg.relax_hands else math.inf
        q = np.asarray(state.q, float)
        next_q = np.asarray(next_q, float)
        a, b = self._ends(q)
        dq, ddq = np.asarray(state.dq, float), np.asarray(state.ddq, float)
        moving = bool(np.abs(dq).max() > MOVING_RAD_S or np.abs(next_q - q).max() > MOVING_RAD_S * self.period)
        t_s = s_s = v_bound = 0.0
        radii = self.capsules.radii
        if moving:
            t_s, q_stop = self._stopper(state)
            # Cheap bounds first; the exact terms only where they do not show the margin holds.
            if not exact:
                v_bound, s_bound = _bounds(q, dq, ddq, next_q, self.period, self._lever, self.stop_limits.jerk, t_s)
                out = _margins(body.points, body.radius, speed, a, b, radii, a, b, self.period, t_r, t_s, s_bound,
                               v_bound, const, False, slower, _ISO_SPAN, stale)
                if out[0][out[4]] - out[2][out[4]] >= 0.0:
                    self._last = (out, body)
                    return self._result(out, body, s_bound, t_s, exact=False)
            # Exact: the closest points' velocity over the next period, and the stop's path (through its
            # middle) of every capsule end.
            a1, b1 = self._ends(next_q)
            s_s = _path(a, b, *self._ends(self._stopper.at(0.5 * t_s)), *self._ends(q_stop))
        else:
            a1, b1 = a, b
        out = _margins(body.points, body.radius, speed, a, b, radii, a1, b1, self.period, t_r, t_s, s_s, v_bound,
                       const, moving, slower, _ISO_SPAN, stale)
        self._last = (out, body)
        return self._result(out, body, s_s, t_s)

    @staticmethod
    def _result(out, body: BodyPoints, s_s: float, t_s: float, exact: bool = True) -> Separation:
        d, v_r, sp, arm, i = out
        return Separation(float(d[i]), float(sp[i]), float(d[i] - sp[i]), body.points[i], arm[i],
                          PARTS[int(body.part[i])], float(v_r[i]), s_s, t_s, float(d.min()), exact)

    # -- the decision ----------------------------------------------------------------------------
    def allowed_scale(self, sep: Separation, v_h: float) -> float:
        """The speed scale that keeps the arm's speed towards the worker within the closed-form SSM bound
        at separation ``sep.d``: the bound over the speed the arm would have there unscaled (its speed
        towards the worker now over the current scale, and at least ``speed_floor_m_s``, so an arm about
        to set off towards the worker is not let go at full speed). 0 when no speed is safe."""
        cfg = self.config
        a, t_r = cfg.decel_m_s2, self.reaction
        inner = v_h**2 + (a * t_r) ** 2 - 2 * a * cfg.constant_m + 2 * a * sep.d
        v = math.sqrt(inner) - (a * t_r + v_h) if inner > 0 else 0.0
        unscaled = max(sep.v_r / max(self.scale, 1e-9) if sep.exact else 0.0, cfg.speed_floor_m_s)
        return min(max(v, 0.0) / unscaled, 1.0)

    def update(self, t: float, state: JointState, next_q, body: BodyPoints, speed: np.ndarray) -> SafetyTick:
        """Measure, then decide: a protective stop, its end, or a new speed scale (None: carry on)."""
        cfg = self.config
        sep = self.separation(state, next_q, body, speed)
        if cfg.mode == SafetyMode.OFF:
            return SafetyTick(t, sep, 1.0, False, None)
        forbid, allowed = self._allowed(sep)
        if self.stopped:
            return self._held(t, sep, allowed, not forbid and sep.margin >= cfg.resume_margin_m
                              or cfg.mode == SafetyMode.HYBRID and not forbid)
        if forbid:
            return self._stop(t, sep, forbid)
        if cfg.mode in (SafetyMode.SCALE, SafetyMode.HYBRID):
            if allowed < cfg.min_scale:
                return self._stop(t, sep, f"no safe speed at d {sep.d:.3f} m ({sep.part})")
            new = self._quantised(allowed)
            if new < self.scale or new >= self.scale + 0.1 - 1e-9:  # slow down at once, speed up in steps
                self.scale = new
                return SafetyTick(t, sep, new, False, "scale", f"speed x{new:.2f} at d {sep.d:.3f} m")
        return SafetyTick(t, sep, self.scale, False, None)

    def _allowed(self, sep: Separation) -> tuple[str, float]:
        """Why the arm must stop now ("" if it need not), and the speed scale the mode allows: ``stop`` 1
        (or a stop on a negative margin), ``scale`` the SSM bound's, ``hybrid`` the larger of the SSM
        bound's (where the margin holds) and power and force limiting's for the points inside S_p."""
        cfg = self.config
        ssm = self.allowed_scale(sep, _speed(sep, cfg)) if cfg.mode != SafetyMode.STOP else 1.0
        if cfg.mode != SafetyMode.HYBRID:
            return (f"d {sep.d:.3f} m < S_p {sep.protective:.3f} m ({sep.part})" if sep.margin < 0.0 else ""), ssm
        return self._hybrid(sep, ssm)

    def _hybrid(self, sep: Separation, ssm: float) -> tuple[str, float]:
        """``hybrid``: the head kept clear by SSM (its own bound slows the arm; inside S_p, a stop), the
        hands and forearms by SSM where their margin holds and by power and force limiting inside it."""
        cfg = self.config  # T_r + a period below: the layer acts for the next one
        (d, v_r, sp, arm, _i), body = self._last
        near = cfg.constant_m + cfg.clamp_hand_speed_m_s * cfg.latency_s  # a low hand seen latency_s ago
        forbid, pfl = self.contact.assess(d, v_r, sp, arm, body, self.scale, self.reaction + self.period, sep.stop_time,
                                          near, touching_m=near if sep.stop_time > 0.0 else 0.0)
        rest = cfg.body_speed_m_s * self.reaction + cfg.constant_m  # the head's S_p with the arm at rest
        head = self.contact.keep_head(d, sp, body, self.scale, rest, cfg.resume_margin_m)
        return forbid, min(head, max(ssm if sep.margin >= 0.0 else 0.0, pfl))

    def _held(self, t: float, sep: Separation, allowed: float, clear: bool) -> SafetyTick:
        """A protective stop under way: it ends once ``clear`` (and a safe speed) has held ``release_s``."""
        cfg = self.config
        if clear and allowed >= cfg.min_scale:
            self._clear_since = t if self._clear_since is None else self._clear_since
        else:
            self._clear_since = None
        if self._clear_since is not None and t - self._clear_since >= cfg.release_s - 1e-9:
            self.stopped, self._clear_since = False, None
            self.scale = self._quantised(allowed)
            return SafetyTick(t, sep, self.scale, False, "resume", f"clear for {cfg.release_s:g} s")
        return SafetyTick(t, sep, self.scale, True, None)

    def _stop(self, t: float, sep: Separation, reason: str) -> SafetyTick:
        self.stopped, self._clear_since = True, None
        return SafetyTick(t, sep, self.scale, True, "stop", "protective stop: " + reason)

    def _quantised(self, scale: float) -> float:
        """Down to a multiple of 0.05 (fewer re-plans), at most 1 and at least ``min_scale``."""
        return max(min(math.floor(scale * 20 + 1e-9) / 20, 1.0), self.config.min_scale)
