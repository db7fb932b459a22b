"""GoalEstimator: goals in, Observations in, Estimates out (docs/design.md, "The estimator, exactly")."""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from hair.errors import InvalidInputError
from hair.estimation.direction import Origin, Trail
from hair.estimation.emission import emission_one, likelihood_emission_one, log_list
from hair.estimation.fixation import GazeMotion
from hair.estimation.goal_edits import GoalEdits
from hair.estimation.hmm import ForwardFilter, ViterbiDecoder
from hair.estimation.params import MAX_DWELL_DT_S, SPEED_BASELINE_S, EstimatorParams
from hair.estimation.presets import resolve_params
from hair.estimation.validation import (
    gaze_validation,
    gaze_validation_one,
    motion_validation,
    motion_validation_one,
    nearest_two,
)
from hair.estimation.whole_trace import WholeTrace, _readonly
from hair.types import IRRATIONAL, NAN_POINT, UNKNOWN, Estimate, Goal, Observation

__all__ = ["GoalEstimator"]

SCALAR_GOALS = 12
"""Up to this many goals, an online update computes validation on Python floats (numpy's per-call
overhead dominates for a handful of goals); above it, with the batched numpy forms."""



class GoalEstimator(GoalEdits, WholeTrace):
    """Online estimate of the worker's goal from hand, HMD position and HMD forward axis.

    Args:
        goals: The goal objects, in the order of :attr:`Estimate.probs`. May be empty.
        preset: Name of a parameter preset (see :data:`~hair.estimation.presets.PRESETS`): ``hair``
            (the default, the improved preset) or ``paper`` (the HAIR paper exactly).
        **params: Overrides of single parameters (fields of :class:`EstimatorParams`).

    Memory and time per :meth:`update` do not depend on how long the run has been going.
    """

    def __init__(self, goals: Iterable[Goal] = (), preset: str = "hair", **params: Any) -> None:
        self.params: EstimatorParams = resolve_params(preset, **params)
        self.preset = preset
        goals = tuple(goals)
        for goal in goals:
            if not isinstance(goal, Goal):
                raise InvalidInputError(f"goals must be Goal values, got {goal!r}")
        ids = [goal.id for goal in goals]
        dup = sorted({i for i in ids if ids.count(i) > 1})
        if dup:
            raise InvalidInputError(f"goal ids must be unique, got duplicates {dup} in {ids}")
        self.params.transition.check(len(goals))
        self._goals = goals
        self._viterbi = ViterbiDecoder(self.params.transition, len(goals), self.params.lag)
        self._forward = (
            ForwardFilter(self.params.transition, len(goals)) if self.params.decoder == "forward" else None
        )
        self._refresh_goal_arrays()
        self.reset()

    # -- goals -----------------------------------------------------------------------------------
    @property
    def goals(self) -> tuple[Goal, ...]:
        return self._goals

    @property
    def goal_ids(self) -> tuple[str, ...]:
        return self._ids

    @property
    def labels(self) -> tuple[str, ...]:
        """State labels in probability order: goal ids, unknown, irrational."""
        return self._labels

    def _refresh_goal_arrays(self) -> None:
        self._ids = tuple(goal.id for goal in self._goals)
        self._labels = (*self._ids, UNKNOWN, IRRATIONAL)
        self._positions = np.array([goal.position for goal in self._goals], dtype=float).reshape(-1, 3)
        self._points = [tuple(p) for p in self._positions.tolist()]

    # -- state -----------------------------------------------------------------------------------
    def reset(self) -> None:
        """Forget everything observed; keep the goals. The belief returns to Π (all unknown)."""
        g = len(self._goals)
        self._pending = None  # a compiled run's trace, not yet folded into this state (whole_trace)
        self._viterbi.reset()
        if self._forward is not None:
            self._forward.reset()
        self._prev: tuple[float, float, float] | None = None  # l': hand position of the previous update
        self._t_hand: float | None = None  # time of the last sample with a hand (for the dwell evidence)
        self._smoothed: tuple[float, float, float] | None = None  # low-passed hand point (hand_tau)
        self._recent_hand: deque[tuple[float, tuple[float, float, float]]] = deque()  # (t, point), dwell_speed
        self._trail = Trail(self.params.dir_window)  # the hand's recent samples (kappa_dir, kappa_origin)
        p = self.params
        self._origin = Origin(p.kappa_origin, p.origin_speed, p.origin_min_m, p.origin_cap, p.dir_planar)
        self._origin_moved = True  # whether this sample moved the origin (kappa_origin)
        self._t_obs: float | None = None  # time of the previous sample (gaze_dt)
        self._t_update: float | None = None  # time of the previous update (transition_dt)
        self._window: deque[list[float]] = deque(maxlen=self.params.m - 1)  # last m - 1 vectors v
        self._counts = [0] * g  # updates each goal has in the window, capped at m - 1
        # the gaze's recent motion and the latest head position (commit_fixation, commit_heading)
        self._gaze_motion = GazeMotion(self.params.fixation_window) if self.params.fixation_gate else None
        self._head: np.ndarray | None = None
        self._last = self._belief(0.0, False, np.full(g, np.nan), 0.0)
        self._recent: deque[str] = deque(maxlen=max(self.params.smooth, 1))

    def _state_index(self, probs: Sequence[float], map_index: int, gaze: bool = True) -> int:
        """The reported state: the MAP state, or under ``commit`` the top goal once it is probable enough
        (``commit_no_gaze`` instead for a sample without gaze, whose evidence is weaker;
        ``commit_fixation`` for one whose gaze is at rest, ``commit_heading`` for the goal it heads for)."""
        p = self.params
        commit = p.commit if (gaze or p.commit_no_gaze is None) else p.commit_no_gaze
        if commit is None:
            return map_index
        g = len(self._ids)
        if g:
            k = max(range(g), key=probs.__getitem__)
            if probs[k] >= commit:
                return k
            # The gaze gates, read only for a top goal between their threshold and ``commit``.
            if gaze and p.fixation_gate and (
                    (p.commit_fixation is not None and probs[k] >= p.commit_fixation and self._gaze_resting())
                    or (p.commit_heading is not None and probs[k] >= p.commit_heading and self._heading_goal() == k)):
                return k
        return g if probs[g] >= probs[g + 1] else g + 1

    def _belief(self, t: float, updated: bool, v: np.ndarray, phi: float, gaze: bool = True) -> Estimate:
        """An Estimate of the decoders' current belief; ``gaze``: whether the sample had one."""
        dec = self._forward if self._forward is not None else self._viterbi
        probs = self._forward.belief if self._forward is not None else self._viterbi.probs()
        state = self._state_index(probs, dec.map_state(), gaze)
        return Estimate(t, _readonly(np.array(probs)), self._ids, self._labels[state], updated, _readonly(v), phi)

    def _stand(self, t: float) -> Estimate:
        last = self._last
        return Estimate(t, last.probs, last.goal_ids, last.state, False, last.validation, last.phi)

    @property
    def estimate(self) -> Estimate:
        """The latest estimate."""
        self._catch_up()
        return self._last

    def path(self) -> list[str]:
        """The most probable state sequence (Viterbi) over the last ``lag`` updates, oldest first.

        It restarts when goals are added or removed."""
        self._catch_up()
        labels = self._labels
        return [labels[i] for i in self._viterbi.path()]

    # -- the recursion ---------------------------------------------------------------------------
    def _step(self, b: Sequence[float], t: float) -> bool:
        """Fold one emission at time ``t`` into the decoders; False if it zeroed every state (nothing
        changes then). Under ``transition_dt`` the transition spans the time since the previous update."""
        tdt = self.params.transition_dt
        if tdt > 0:
            dt = tdt if self._t_update is None else min(max(t - self._t_update, 0.0), MAX_DWELL_DT_S)
            k = round(dt / tdt, 6)  # time stamps jitter in their last bits: keep the decoders' cached terms
            self._viterbi.interval(k)
            if self._forward is not None:
                self._forward.interval(k)
        ok = self._viterbi.step(log_list(b))
        if self._forward is not None:
            ok = self._forward.step(b)
        return ok

    def _push(self, v: list[float]) -> float:
        """Append v to the φ window and return φ (max over goals of the window mean)."""
        g = len(v)
        if g == 0:
            return 0.0
        m = self.params.m
        sums = [sum(col) for col in zip(*self._window, v)] if self._window else list(v)
        counts = self._counts
        means = [s / min(c + 1, m) for s, c in zip(sums, counts)]
        phi = max(means) if self.params.phi_mode == "max" else sum(means) / g
        if m > 1:
            self._window.append(v)
            self._counts = [min(c + 1, m - 1) for c in counts]
        return phi

    def _smooth(self, estimate: Estimate) -> Estimate:
        """With ``smooth`` = k, report the most frequent of the last k states (ties: the latest)."""
        k = self.params.smooth
        if not k:
            return estimate
        self._recent.append(estimate.state)
        recent = list(self._recent)
        best = max(set(recent), key=lambda st: (recent.count(st), len(recent) - recent[::-1].index(st)))
        return estimate if best == estimate.state else estimate._replace(state=best)

    def update(self, obs: Observation) -> Estimate:
        """Fold in one observation. Without a hand, or without hand motion, the estimate stands."""
        if self._pending is not None:
            self._catch_up()
        return self._smooth(self._update(obs))

    def _update(self, obs: Observation) -> Estimate:
        if not isinstance(obs, Observation):
            raise InvalidInputError(f"update expects an Observation, got {obs!r}")
        p = self.params
        if p.gaze_off_goals > 0 and obs.gaze is not None and self._points and self._off_goals(obs):
            obs = obs.without_gaze()
        kappa_gaze, gaze = self._gaze_input(obs)
        if self._gaze_motion is not None:
            self._follow_gaze(obs, gaze)
        prev = self._prev
        hand, dt, speed, moved = self._hand_step(obs)
        if not moved:
            if p.emission == "likelihood" and self._points:
                dwell = (self._near_evidence(hand, p.dwell * dt)
                         if (hand is not None and p.dwell > 0 and speed < p.dwell_speed) else None)
                if (p.gaze_updates and gaze is not None) or dwell is not None:
                    return self._still_update(obs, dwell, gaze, kappa_gaze)
            return self._stand(obs.t)
        self._prev = hand
        head = None if obs.head is None else tuple(obs.head.tolist())
        if len(self._points) <= SCALAR_GOALS:
            m = motion_validation_one(prev, hand, self._points, p.validation)
            s = gaze_validation_one(head, gaze, self._points)
        else:
            m = motion_validation(np.array([prev]), np.array([hand]), self._positions, p.validation)[0].tolist()
            s = gaze_validation(np.array([head or NAN_POINT]), np.array([gaze or NAN_POINT]), self._positions)[0].tolist()
        v = [a * b for a, b in zip(m, s)]
        phi = self._push(v)
        varr = _readonly(np.array(v))
        if p.emission == "paper":
            b = emission_one(v, phi, p.phi_threshold)
        else:
            extra = self._near_evidence(hand, p.kappa_near) if (p.kappa_near > 0 and self._points) else None
            if p.kappa_dir > 0:
                extra = self._trail.evidence(hand, self._points, p.kappa_dir, p.dir_min_m, p.dir_planar, extra)
            if p.kappa_origin > 0 and not self._origin_moved:
                extra = self._origin.evidence(hand, self._points, p.origin_with_gaze or gaze is None, extra)
            b = likelihood_emission_one(m, s, phi, p.phi_threshold, p.kappa, kappa_gaze, p.unknown_margin, extra,
                                        p.unknown_floor, p.gaze_cone)
        return self._fold_one(obs, b, varr, phi)

    def _hand_step(self, obs: Observation) -> tuple[tuple[float, float, float] | None, float, float, bool]:
        """The sample's hand point (low-passed under ``hand_tau``; None while lost), the time since the
        previous hand sample (for the dwell), the hand's speed (``dwell_speed``) and whether it moved
        beyond ``min_step`` from l' (the first hand sample only sets l')."""
        p = self.params
        if obs.hand is None:
            self._smoothed = None
            self._recent_hand.clear()
            self._trail.clear()
            return None, 0.0, 0.0, False
        hand = tuple(obs.hand.tolist())
        dt = 0.0 if self._t_hand is None else min(max(obs.t - self._t_hand, 0.0), MAX_DWELL_DT_S)
        self._t_hand = obs.t
        if p.hand_tau > 0:
            hand = self._smooth_hand(hand, dt)
        speed = 0.0 if math.isinf(p.dwell_speed) else self._hand_speed(obs.t, hand)
        if p.kappa_dir > 0 or p.kappa_origin > 0:
            self._trail.push(obs.t, hand)
            if p.kappa_origin > 0 and p.emission == "likelihood":
                self._origin_moved = self._origin.follow(obs.t, hand, self._trail)
        prev = self._prev
        if prev is None:
            self._prev = hand
            return hand, dt, speed, False
        return hand, dt, speed, math.hypot(hand[0] - prev[0], hand[1] - prev[1], hand[2] - prev[2]) > p.min_step

    def _off_goals(self, obs: Observation) -> bool:
        """Whether the gaze points farther than ``gaze_off_goals`` from every goal, though within 90
        degrees of one (``gaze_off_goals``): such a head names no goal, and the sample is read as one
        without gaze. A head turned away from every goal still counts (it says: none of them)."""
        s = gaze_validation_one(tuple(obs.head.tolist()), tuple(obs.gaze.tolist()), self._points)
        best = max(s)
        return 0.0 < best < math.cos(self.params.gaze_off_goals)

    def _follow_gaze(self, obs: Observation, gaze: tuple[float, float, float] | None) -> None:
        """Fold this sample into the gaze's motion, and keep the head position the heading is seen from."""
        self._gaze_motion.push(obs.t, gaze)
        self._head = obs.head

    def _gaze_resting(self) -> bool:
        """Whether the gaze turns slower than ``fixation_speed`` (commit_fixation)."""
        return self._gaze_motion.speed() <= self.params.fixation_speed

    def _heading_goal(self) -> int | None:
        """The goal the gaze is heading for (commit_heading): nearest, by angle from the head, to the gaze
        extrapolated ``fixation_lead`` ahead; None without head, goals or a velocity."""
        if self._head is None or not self._points:
            return None
        ahead = self._gaze_motion.ahead(self.params.fixation_lead)
        if ahead is None:
            return None
        s = gaze_validation_one(tuple(self._head.tolist()), ahead, self._points)
        k = max(range(len(s)), key=s.__getitem__)
        return k if s[k] > 0.0 else None

    def _gaze_input(self, obs: Observation) -> tuple[float, tuple[float, float, float] | None]:
        """The gaze weight kappa_gaze for this sample (scaled by its time step under ``gaze_dt``) and the
        gaze direction (None without one)."""
        p = self.params
        dt = p.gaze_dt if self._t_obs is None else min(max(obs.t - self._t_obs, 0.0), MAX_DWELL_DT_S)
        self._t_obs = obs.t
        kappa_gaze = p.kappa_gaze * dt / p.gaze_dt if p.gaze_dt > 0 else p.kappa_gaze
        return kappa_gaze, None if obs.gaze is None else tuple(obs.gaze.tolist())

    def _hand_speed(self, t: float, hand: tuple[float, float, float]) -> float:
        """The hand's speed [m/s] from the earliest of its samples of the last :data:`SPEED_BASELINE_S`
        (0 at the first sample after a loss), for ``dwell_speed``: a hand coming to rest at a goal dwells
        there, one passing over it on its way does not."""
        recent = self._recent_hand
        recent.append((t, hand))
        while len(recent) > 2 and t - recent[1][0] >= SPEED_BASELINE_S:
            recent.popleft()
        t0, p0 = recent[0]
        return math.hypot(hand[0] - p0[0], hand[1] - p0[1], hand[2] - p0[2]) / (t - t0) if t > t0 else 0.0

    def _smooth_hand(self, hand: tuple[float, float, float], dt: float) -> tuple[float, float, float]:
        """First-order low-pass of the hand point with time constant ``hand_tau`` (restarts after a
        tracking loss): tracking noise averages out over several samples before the direction is taken."""
        s = self._smoothed
        if s is None:
            self._smoothed = hand
            return hand
        w = 1.0 - math.exp(-dt / self.params.hand_tau)
        self._smoothed = (s[0] + w * (hand[0] - s[0]), s[1] + w * (hand[1] - s[1]), s[2] + w * (hand[2] - s[2]))
        return self._smoothed

    def _near_evidence(self, hand: tuple[float, float, float], nats: float) -> list[float] | None:
        """At-goal evidence: ``nats`` for the goal nearest the hand if it lies within ``near_m`` and
        within ``near_ratio`` of the distance to the next nearest, else None (no goal is near, or no
        evidence)."""
        k, best, second = nearest_two(hand, self._points)
        if best >= self.params.near_m or best > self.params.near_ratio * second or nats <= 0.0:
            return None
        out = [0.0] * len(self._points)
        out[k] = nats
        return out

    def _fold_one(self, obs: Observation, b: Sequence[float], v: np.ndarray, phi: float) -> Estimate:
        """Fold one emission into the decoders and make the sample's Estimate (the belief stands, with
        ``updated`` False, if the emission zeroed every state)."""
        if self._step(b, obs.t):
            self._t_update = obs.t
            self._last = self._belief(obs.t, True, v, phi, obs.gaze is not None)
        else:
            last = self._last
            self._last = Estimate(obs.t, last.probs, self._ids, last.state, False, v, phi)
        return self._last

    def _still_update(self, obs: Observation, dwell: list[float] | None, gaze: tuple[float, float, float] | None,
                      kappa_gaze: float) -> Estimate:
        """An update while the hand is still, lost or not yet seen: the motion validation is neutral
        (m = 1) and only the gaze (``gaze_updates``) and the dwell at a goal (``dwell``) speak. Without
        a gaze, the φ window sees the dwelt-at goal as the one the hand is consistent with."""
        p = self.params
        if p.gaze_updates and gaze is not None:
            s = gaze_validation_one(tuple(obs.head.tolist()), gaze, self._points)
            v = list(s)
        else:
            s = [1.0] * len(self._points)
            v = [1.0 if e > 0.0 else 0.0 for e in dwell]
        m = [1.0] * len(s)
        phi = self._push(v)
        b = likelihood_emission_one(m, s, phi, p.phi_threshold, p.kappa, kappa_gaze, p.unknown_margin, dwell,
                                    unknown_floor=p.unknown_floor, gaze_cone=p.gaze_cone)
        return self._fold_one(obs, b, _readonly(np.array(v)), phi)
