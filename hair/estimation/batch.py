"""Many traces at once: the estimator stepped in lockstep over a batch of traces, numpy over the trace axis.

Tuning and the reach benchmark run one estimator over each of hundreds of short traces, and the ``hair``
preset's update is sequential Python (its hand filter, its update selection, its gaze gates depend on the
previous sample). :func:`run_batch` runs the same recursion for every trace of a batch at once: sample k
of every trace in one set of array operations (ragged lengths masked), so the per-sample Python overhead
is paid once per batch, not once per trace. It equals ``GoalEstimator(goals, preset, **params).update``
sample by sample (probabilities to 1e-9, the same states; tests/test_batch.py) for every preset, except
after hand steps under a micrometre with ``min_step`` 0, where the paper's validation divides by a span of
that size and any two formulas part after the ninth digit (there it equals ``run``). Traces
with fewer goals than the most in the batch get padding goals that no evidence, transition or
normalisation ever sees (their probability is exactly 0), so one lockstep serves every goal count; a
trace without goals, or a parameter the lockstep form does not cover (a finite ``dwell_speed``), runs
trace by trace.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from hair.errors import InvalidInputError
from hair.estimation.batch_decode import LockstepDecoding
from hair.estimation.emission import emission
from hair.estimation.params import EstimatorParams, resolve_params
from hair.estimation.validation import NEUTRAL, _circle_extremes
from hair.types import NAN_POINT, Goal, Observation

__all__ = ["BatchResult", "run_batch"]

_MAX_DT = 0.1  # as the estimator: dwell, gaze and transition intervals are capped at this [s]


class BatchResult(NamedTuple):
    """One trace's estimates: per sample the probabilities (n, g + 2; goals, unknown, irrational), the
    reported state's index into ``labels`` and whether the sample updated the belief."""

    labels: tuple[str, ...]
    probs: np.ndarray
    states: np.ndarray
    updated: np.ndarray

    @property
    def state_names(self) -> list[str]:
        return [self.labels[k] for k in self.states]


def run_batch(traces: Sequence[tuple[Sequence[Goal], Sequence[Observation]]], preset: str = "hair",
              **params) -> list[BatchResult]:
    """The estimates of each (goals, observations) trace, as a fresh ``GoalEstimator(goals, preset,
    **params)`` would make them sample by sample (``update``, not ``run``), computed in lockstep."""
    p = resolve_params(preset, **params)
    out: list[BatchResult | None] = [None] * len(traces)
    lockstep, alone = [], []
    for i, (goals, obs) in enumerate(traces):
        if not all(type(o) is Observation for o in obs):  # the exact type first: the common case, fast
            bad = next((o for o in obs if not isinstance(o, Observation)), None)
            if bad is not None:
                raise InvalidInputError(f"run_batch: trace {i} holds {bad!r}, not an Observation")
        (alone if not goals or not math.isinf(p.dwell_speed) or not obs else lockstep).append(i)
    for i in alone:
        from hair.estimation.estimator import GoalEstimator

        est = GoalEstimator(traces[i][0], preset, **params)
        es = [est.update(o) for o in traces[i][1]]
        labels = est.labels
        out[i] = BatchResult(labels, np.array([e.probs for e in es]).reshape(-1, len(labels)),
                             np.array([labels.index(e.state) for e in es], int), np.array([e.updated for e in es], bool))
    if lockstep:
        for i, result in zip(lockstep, _Lockstep(p, [traces[i] for i in lockstep]).run()):
            out[i] = result
    return out  # type: ignore[return-value]


def _stack(rows: list[list], n: int) -> np.ndarray:
    """Traces' per-sample points (None: missing) as one (traces, samples, 3) array, NaN where missing."""
    arr = np.full((len(rows), n, 3), np.nan)
    for i, row in enumerate(rows):
        if row:
            arr[i, : len(row)] = np.array([NAN_POINT if v is None else v for v in row], float)
    return arr


class _Lockstep(LockstepDecoding):
    """The recursion of :class:`~hair.estimation.GoalEstimator` for N traces at once, goals padded to the
    most any trace has (G); ``real`` (N, G) marks each trace's own goals."""

    def __init__(self, p: EstimatorParams, traces: list[tuple[Sequence[Goal], Sequence[Observation]]]) -> None:
        self.p = p
        self.ids = [tuple(goal.id for goal in goals) for goals, _ in traces]
        self.gn = np.array([len(goals) for goals, _ in traces])
        for g in set(self.gn.tolist()):
            p.transition.check(g)
        N, G = len(traces), int(self.gn.max())
        self.N, self.G = N, G
        self.goals = np.full((N, G, 3), np.nan)
        for i, (goals, _) in enumerate(traces):
            self.goals[i, : len(goals)] = [goal.position for goal in goals]
        self.real = np.arange(G)[None, :] < self.gn[:, None]
        self.lengths = np.array([len(obs) for _, obs in traces])
        K = int(self.lengths.max())
        self.K = K
        self.t = np.full((N, K), np.nan)
        for i, (_, obs) in enumerate(traces):
            self.t[i, : len(obs)] = [o.t for o in obs]
        self.hand = _stack([[o.hand for o in obs] for _, obs in traces], K)
        self.head = _stack([[o.head for o in obs] for _, obs in traces], K)
        self.gaze = _stack([[o.gaze for o in obs] for _, obs in traces], K)
        tr = p.transition
        self.beta_each = np.array([tr.beta_each(int(g)) for g in self.gn])

    # -- pieces of the recursion, each over the rows ``r`` it is given -----------------------------
    def gaze_validation(self, r, head, gaze) -> np.ndarray:
        """s (len(r), G); 1 where no gaze (NaN) or a goal at the head; 0 for padding goals."""
        to = self.goals[r] - head[:, None, :]
        dist = np.sqrt((to * to).sum(axis=2))
        with np.errstate(divide="ignore", invalid="ignore"):
            cos = (to * gaze[:, None, :]).sum(axis=2) / dist
        s = np.maximum(cos, 0.0)
        return np.where(self.real[r], np.where(np.isnan(s) | (dist <= 1e-12), 1.0, s), 0.0)

    def motion_validation(self, r, prev, cur) -> np.ndarray:
        goals = self.goals[r]
        d = cur[:, None, :] - goals
        d = np.sqrt((d * d).sum(axis=2))
        step = cur - prev
        rad = np.sqrt((step * step).sum(axis=1))[:, None]
        rel = prev[:, None, :] - goals
        if self.p.validation == "circle":
            base = (rel * rel).sum(axis=2) + rad * rad
            hi, lo = _circle_extremes(rel[:, :, 0], rel[:, :, 1], np)
            d_max = np.sqrt(np.maximum(base + 2.0 * rad * hi, 0.0))
            d_min = np.sqrt(np.maximum(base + 2.0 * rad * lo, 0.0))
        else:
            d_prev = np.sqrt((rel * rel).sum(axis=2))
            d_max, d_min = d_prev + rad, np.abs(d_prev - rad)
        span = d_max - d_min
        flat = span <= 1e-12
        with np.errstate(divide="ignore", invalid="ignore"):
            m = (d_max - d) / np.where(flat, 1.0, span)
        return np.where(self.real[r], np.where(flat, NEUTRAL, np.clip(m, 0.0, 1.0)), 0.0)

    def nearest(self, r, point) -> tuple[np.ndarray, np.ndarray]:
        """Each row's nearest goal and whether the hand is in its at-goal zone (within near_m, and no
        farther than near_ratio times the next nearest)."""
        d = point[:, None, :] - self.goals[r]
        d = np.where(self.real[r], np.sqrt((d * d).sum(axis=2)), np.inf)
        part = np.partition(d, 1, axis=1) if self.G > 1 else np.concatenate([d, np.full((len(r), 1), np.inf)], 1)
        first, second = part[:, 0], part[:, 1]
        zone = (first < self.p.near_m) & (first <= self.p.near_ratio * second)
        return d.argmin(axis=1), zone

    def push(self, r, v) -> np.ndarray:
        """φ of each row's new vector v, the window advanced (GoalEstimator._push)."""
        m = self.p.m
        sums = self.window[r].sum(axis=1) + v
        means = sums / np.minimum(self.counts[r] + 1, m)[:, None]
        phi = means.max(axis=1) if self.p.phi_mode == "max" else means.sum(axis=1) / self.gn[r]
        if m > 1:
            self.window[r, self.whead[r]] = v
            self.whead[r] = (self.whead[r] + 1) % (m - 1)
            self.counts[r] = np.minimum(self.counts[r] + 1, m - 1)
        return phi

    def likelihood(self, r, m, s, phi, kg, extra) -> np.ndarray:
        """likelihood_emission_one, row by row, with each row's kappa_gaze ``kg``."""
        p, G = self.p, self.G
        real = self.real[r]
        goal = np.where(real, p.kappa * (m - 1.0) + kg[:, None] * (s - 1.0) + extra, -np.inf)
        top2 = np.partition(goal, G - 2, axis=1)[:, G - 2:] if G > 1 else np.repeat(goal, 2, axis=1)
        top = top2[:, 1]
        gap = np.where(self.gn[r] > 1, top - top2[:, 0], p.unknown_margin)
        unknown = np.maximum(top - np.minimum(gap, p.unknown_margin), -p.unknown_floor)
        if p.gaze_cone > 0:
            cone = p.kappa * (m.max(axis=1) - 1.0) + kg * (math.cos(p.gaze_cone) - 1.0)
            unknown = np.where(((s != 1.0) & real).any(axis=1), np.maximum(unknown, cone), unknown)
        ref = np.maximum(top, unknown)
        raw = np.zeros((len(r), G + 2))
        raw[:, :G] = np.exp(goal - ref[:, None])
        raw[:, G] = np.exp(unknown - ref)
        b = raw / raw.sum(axis=1, keepdims=True)
        low = ~(phi > p.phi_threshold)
        if low.any():
            b[low] = emission(m[low] * s[low], phi[low], p.phi_threshold)
        return b

    # -- the loop ------------------------------------------------------------------------------------
    def _reset(self) -> None:
        p, N, G, K = self.p, self.N, self.G, self.K
        self.prev = np.full((N, 3), np.nan)
        self.t_hand = np.full(N, np.nan)
        self.smoothed = np.full((N, 3), np.nan)
        self.t_obs = np.full(N, np.nan)
        self.t_update = np.full(N, np.nan)
        self.window = np.zeros((N, max(p.m - 1, 1), G))
        self.whead = np.zeros(N, int)
        self.counts = np.zeros(N, int)
        self.belief = np.zeros((N, G + 2))
        self.belief[:, G] = 1.0
        self.log_delta = np.full((N, G + 2), -np.inf)
        self.log_delta[:, G] = 0.0
        self.started = np.zeros(N, bool)
        if p.fixation_gate:
            self.gt = np.full((N, K + 1), np.inf)
            self.gv = np.zeros((N, K + 1, 3))
            self.gstart = np.zeros(N, int)
            self.gend = np.zeros(N, int)
            self.head_seen = np.full((N, 3), np.nan)

    def run(self) -> list[BatchResult]:
        p, N, G, K = self.p, self.N, self.G, self.K
        self._reset()
        last_p = self.belief.copy()
        last_s = self.state(np.arange(N), last_p, np.ones(N, bool))
        P = np.zeros((N, K, G + 2))
        S = np.zeros((N, K), int)
        U = np.zeros((N, K), bool)
        recent = np.full((N, max(p.smooth, 1)), -1)
        for k in range(K):
            r = np.flatnonzero(k < self.lengths)
            ok = self.step(r, k)
            done = r[ok]
            if done.size:
                probs = self.probs(done)
                last_p[done] = probs
                last_s[done] = self.state(done, probs, self._has_gaze[ok])
            P[r, k] = last_p[r]
            U[r, k] = ok
            S[r, k] = self.smoothed_state(r, last_s[r], recent) if p.smooth else last_s[r]
        out = []
        for i in range(N):
            g, n = int(self.gn[i]), int(self.lengths[i])
            cols = [*range(g), G, G + 1]
            states = S[i, :n]
            states = np.where(states >= G, states - G + g, states)
            out.append(BatchResult((*self.ids[i], "unknown", "irrational"), P[i, :n][:, cols], states, U[i, :n]))
        return out

    def step(self, r: np.ndarray, k: int) -> np.ndarray:
        """Sample k of rows r (GoalEstimator._update); returns which rows updated their belief."""
        p, G = self.p, self.G
        t = self.t[r, k]
        s, kg = self._gaze_inputs(r, k, t)
        point, prev, dt, seen, moved = self._hand_inputs(r, k, t)
        extra, use_gaze, still = self._evidence(r, point, dt, seen, moved)
        rows = np.flatnonzero(moved | still)
        if not rows.size:
            return np.zeros(len(r), bool)
        rr, mv = r[rows], moved[rows]
        m = np.ones((rows.size, G))
        if mv.any():
            m[mv] = self.motion_validation(rr[mv], prev[rows][mv], point[rows][mv])
        sr, gz = s[rows], use_gaze[rows]
        if p.emission == "likelihood":  # a still update reads the gaze only when it updates from it
            sr = np.where((mv | gz)[:, None], sr, self.real[rr].astype(float))
            v = np.where(mv[:, None], m * sr, np.where(gz[:, None], sr, (extra[rows] > 0.0) * 1.0))
            b = self.likelihood(rr, m, sr, self.push(rr, v), kg[rows], extra[rows])
        else:
            v = m * sr
            b = emission(v, self.push(rr, v), p.phi_threshold)
        ok_rows = self.fold(rr, b, self.terms(rr, self._scale(rr, t[rows])))
        self.t_update[rr[ok_rows]] = t[rows][ok_rows]
        ok = np.zeros(len(r), bool)
        ok[rows] = ok_rows
        return ok

    def _gaze_inputs(self, r, k, t):
        """The gaze validation s of the sample (neutral where the gaze points off every goal) and each
        row's kappa_gaze for its time step; the gaze window advanced; ``_has_gaze`` set."""
        p = self.p
        head, gaze = self.head[r, k], self.gaze[r, k]
        has_gaze = ~np.isnan(gaze[:, 0])
        s = self.real[r].astype(float)  # no gaze: 1 for every goal (0 for padding goals)
        if has_gaze.any():
            s[has_gaze] = self.gaze_validation(r[has_gaze], head[has_gaze], gaze[has_gaze])
        if p.gaze_off_goals > 0 and has_gaze.any():
            best = s.max(axis=1)
            off = has_gaze & (best > 0.0) & (best < math.cos(p.gaze_off_goals))
            if off.any():
                head, gaze = head.copy(), gaze.copy()
                head[off], gaze[off] = np.nan, np.nan
                has_gaze &= ~off
                s[off] = self.real[r[off]].astype(float)
        self._has_gaze = has_gaze
        gdt = np.where(np.isnan(self.t_obs[r]), p.gaze_dt, np.clip(t - self.t_obs[r], 0.0, _MAX_DT))
        self.t_obs[r] = t
        kg = p.kappa_gaze * gdt / p.gaze_dt if p.gaze_dt > 0 else np.full(len(r), p.kappa_gaze)
        if p.fixation_gate and has_gaze.any():  # a row's window moves on when it is next read, with a gaze
            self.follow_gaze(r[has_gaze], t[has_gaze], gaze[has_gaze], head[has_gaze])
        return s, kg

    def _hand_inputs(self, r, k, t):
        """The (low-passed) hand point, l', the time since the last hand sample, whether the hand is seen
        and whether it moved beyond min_step; l' advanced."""
        p = self.p
        hand = self.hand[r, k]
        seen = ~np.isnan(hand[:, 0])
        dt = np.where(seen & ~np.isnan(self.t_hand[r]), np.clip(t - self.t_hand[r], 0.0, _MAX_DT), 0.0)
        self.t_hand[r[seen]] = t[seen]
        point = hand
        if p.hand_tau > 0:
            sm = self.smoothed[r]
            cont = seen & ~np.isnan(sm[:, 0])
            w = 1.0 - np.exp(-dt / p.hand_tau)
            point = np.where(cont[:, None], sm + w[:, None] * (hand - sm), hand)
            self.smoothed[r] = np.where(seen[:, None], point, np.nan)
        prev = self.prev[r]
        first = seen & np.isnan(prev[:, 0])
        step = point - prev
        moved = seen & ~first & (np.sqrt((step * step).sum(axis=1)) > p.min_step)
        self.prev[r[first | moved]] = point[first | moved]
        return point, prev, dt, seen, moved

    def _evidence(self, r, point, dt, seen, moved):
        """The at-goal evidence per row (kappa_near for a move, dwell for a still hand), which still rows
        update from the gaze, and which still rows update at all."""
        p, G = self.p, self.G
        extra = np.zeros((len(r), G))
        none = np.zeros(len(r), bool)
        if p.emission != "likelihood":
            return extra, none, none
        if p.kappa_near > 0 or p.dwell > 0:
            near_k, zone = self.nearest(r, np.where(seen[:, None], point, 0.0))
            zone &= seen
        if p.kappa_near > 0:
            hit = moved & zone
            extra[np.flatnonzero(hit), near_k[hit]] = p.kappa_near
        has_dwell = none
        if p.dwell > 0:
            nats = p.dwell * dt
            has_dwell = ~moved & zone & (nats > 0.0)
            extra[np.flatnonzero(has_dwell), near_k[has_dwell]] = nats[has_dwell]
        use_gaze = ~moved & (p.gaze_updates & self._has_gaze)
        return extra, use_gaze, use_gaze | has_dwell

    def _scale(self, rr, t) -> np.ndarray:
        """Each updating row's transition time scale (transition_dt; 1 without)."""
        p = self.p
        if p.transition_dt <= 0:
            return np.ones(len(rr))
        tu = self.t_update[rr]
        tdt = np.where(np.isnan(tu), p.transition_dt, np.clip(t - tu, 0.0, _MAX_DT))
        # as the estimator: Python's round (numpy's can differ in the last digit), once per distinct value
        values, back = np.unique(tdt / p.transition_dt, return_inverse=True)
        return np.array([round(x, 6) for x in values.tolist()])[back]
