"""Many traces at once: the estimator stepped in lockstep over a batch of traces, numpy over the trace axis.

Tuning and the reach benchmark run one estimator over each of hundreds of short traces, and the ``hair``
preset's update is sequential Python (its hand filter, its update selection, its gaze gates depend on the
previous sample). :func:`run_batch` runs the same recursion for every trace of a batch at once: sample k
of every trace in one set of array operations (ragged lengths masked), so the per-sample Python overhead
is paid once per batch, not once per trace. It equals ``GoalEstimator(goals, preset, **params).update``
sample by sample (probabilities to 1e-9, the same states; tests/test_batch.py) for every preset. Traces
are grouped by their number of goals; a parameter set the lockstep form does not cover (a finite
``dwell_speed``) runs trace by trace.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from hair.errors import InvalidInputError
from hair.estimation.emission import emission
from hair.estimation.params import EstimatorParams, resolve_params
from hair.estimation.validation import NEUTRAL, _circle_extremes
from hair.types import Goal, Observation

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
    groups: dict[int, list[int]] = {}
    for i, (goals, obs) in enumerate(traces):
        for o in obs:
            if not isinstance(o, Observation):
                raise InvalidInputError(f"run_batch: trace {i} holds {o!r}, not an Observation")
        groups.setdefault(len(goals), []).append(i)
    for g, members in groups.items():
        if g == 0 or not math.isinf(p.dwell_speed):
            from hair.estimation.estimator import GoalEstimator

            for i in members:
                est = GoalEstimator(traces[i][0], preset, **params)
                es = [est.update(o) for o in traces[i][1]]
                labels = est.labels
                out[i] = BatchResult(labels, np.array([e.probs for e in es]).reshape(-1, g + 2),
                                     np.array([labels.index(e.state) for e in es], int), np.array([e.updated for e in es]))
            continue
        for i, result in zip(members, _Lockstep(p, [traces[i] for i in members]).run()):
            out[i] = result
    return out  # type: ignore[return-value]


def _stack(rows: list[list], n: int, width: int) -> np.ndarray:
    """Traces' per-sample vectors (None: missing) as one (traces, samples, width) array of NaN padding."""
    arr = np.full((len(rows), n, width), np.nan)
    for i, row in enumerate(rows):
        for k, v in enumerate(row):
            if v is not None:
                arr[i, k] = v
    return arr


class _Lockstep:
    """The recursion of :class:`~hair.estimation.GoalEstimator` for N traces with g goals each."""

    def __init__(self, p: EstimatorParams, traces: list[tuple[Sequence[Goal], Sequence[Observation]]]) -> None:
        self.p = p
        self.ids = [tuple(goal.id for goal in goals) for goals, _ in traces]
        self.goals = np.array([[goal.position for goal in goals] for goals, _ in traces], float)  # (N, g, 3)
        N, g = self.goals.shape[:2]
        self.N, self.g = N, g
        self.lengths = np.array([len(obs) for _, obs in traces])
        K = int(self.lengths.max()) if N else 0
        self.K = K
        self.t = np.full((N, K), np.nan)
        for i, (_, obs) in enumerate(traces):
            self.t[i, : len(obs)] = [o.t for o in obs]
        self.hand = _stack([[o.hand for o in obs] for _, obs in traces], K, 3)
        self.head = _stack([[o.head for o in obs] for _, obs in traces], K, 3)
        self.gaze = _stack([[o.gaze for o in obs] for _, obs in traces], K, 3)
        p.transition.check(g)

    # -- pieces of the recursion, each over the rows ``r`` it is given -----------------------------
    def gaze_validation(self, r, head, gaze) -> np.ndarray:
        """s (len(r), g); 1 where no gaze (NaN) or a goal at the head."""
        to = self.goals[r] - head[:, None, :]
        dist = np.linalg.norm(to, axis=2)
        with np.errstate(divide="ignore", invalid="ignore"):
            cos = np.einsum("ngk,nk->ng", to, gaze) / dist
        s = np.maximum(cos, 0.0)
        return np.where(np.isnan(s) | (dist <= 1e-12), 1.0, s)

    def motion_validation(self, r, prev, cur) -> np.ndarray:
        goals = self.goals[r]
        rad = np.linalg.norm(cur - prev, axis=1)[:, None]
        if self.p.validation == "circle":
            rel = prev[:, None, :] - goals
            base = (rel * rel).sum(axis=2) + rad * rad
            hi, lo = _circle_extremes(rel[:, :, 0], rel[:, :, 1], np)
            d_max = np.sqrt(np.maximum(base + 2.0 * rad * hi, 0.0))
            d_min = np.sqrt(np.maximum(base + 2.0 * rad * lo, 0.0))
        else:
            d_prev = np.linalg.norm(prev[:, None, :] - goals, axis=2)
            d_max, d_min = d_prev + rad, np.abs(d_prev - rad)
        d = np.linalg.norm(cur[:, None, :] - goals, axis=2)
        span = d_max - d_min
        flat = span <= 1e-12
        with np.errstate(divide="ignore", invalid="ignore"):
            m = (d_max - d) / np.where(flat, 1.0, span)
        return np.where(flat, NEUTRAL, np.clip(m, 0.0, 1.0))

    def near(self, r, hand, nats) -> np.ndarray:
        """At-goal evidence (len(r), g): ``nats`` for the nearest goal within near_m and near_ratio, 0 else
        (a row of zeros: none)."""
        d = np.linalg.norm(hand[:, None, :] - self.goals[r], axis=2)
        k = d.argmin(axis=1)
        rows = np.arange(len(r))
        first = d[rows, k]
        masked = d.copy()
        masked[rows, k] = np.inf
        second = masked.min(axis=1) if self.g > 1 else np.full(len(r), np.inf)
        ok = (first < self.p.near_m) & (first <= self.p.near_ratio * second) & (nats > 0.0)
        out = np.zeros((len(r), self.g))
        out[rows[ok], k[ok]] = np.broadcast_to(nats, len(r))[ok]
        return out

    def push(self, r, v) -> np.ndarray:
        """φ of each row's new vector v, the window advanced (GoalEstimator._push)."""
        m = self.p.m
        sums = self.window[r].sum(axis=1) + v
        means = sums / np.minimum(self.counts[r] + 1, m)[:, None]
        phi = means.max(axis=1) if self.p.phi_mode == "max" else means.mean(axis=1)
        if m > 1:
            self.window[r, self.whead[r]] = v
            self.whead[r] = (self.whead[r] + 1) % (m - 1)
            self.counts[r] = np.minimum(self.counts[r] + 1, m - 1)
        return phi

    def likelihood(self, m, s, phi, kg, extra) -> np.ndarray:
        """likelihood_emission_one, row by row, with each row's kappa_gaze ``kg``."""
        p, g = self.p, self.g
        goal = p.kappa * (m - 1.0) + kg[:, None] * (s - 1.0) + extra
        top = goal.max(axis=1)
        second = np.sort(goal, axis=1)[:, -2] if g > 1 else None
        gap = top - second if g > 1 else np.full(len(top), p.unknown_margin)
        unknown = np.maximum(top - np.minimum(gap, p.unknown_margin), -p.unknown_floor)
        if p.gaze_cone > 0:
            cone = p.kappa * (m.max(axis=1) - 1.0) + kg * (math.cos(p.gaze_cone) - 1.0)
            unknown = np.where((s != 1.0).any(axis=1), np.maximum(unknown, cone), unknown)
        ref = np.maximum(top, unknown)
        raw = np.zeros((len(top), g + 2))
        raw[:, :g] = np.exp(goal - ref[:, None])
        raw[:, g] = np.exp(unknown - ref)
        b = raw / raw.sum(axis=1, keepdims=True)
        paper = emission(m * s, phi, p.phi_threshold)
        return np.where((phi > p.phi_threshold)[:, None], b, paper)

    def terms(self, k: np.ndarray) -> dict[str, np.ndarray]:
        """The transition terms of each row for its time scale k (hmm._Terms, vectorised)."""
        tr, g = self.p.transition, self.g
        alpha = np.full(k.shape, tr.alpha)
        delta = np.full(k.shape, tr.delta)
        u2g = np.full(k.shape, tr.beta_each(g))
        u2x = np.full(k.shape, tr.gamma)
        scaled = k != 1.0
        if scaled.any():
            ks = k[scaled]
            alpha[scaled] = 1.0 - (1.0 - tr.alpha) ** ks
            delta[scaled] = 1.0 - (1.0 - tr.delta) ** ks
            out = g * tr.beta_each(g) + tr.gamma
            if out > 0.0:
                scale = (1.0 - (1.0 - min(out, 1.0)) ** ks) / out
                u2g[scaled] *= scale
                u2x[scaled] *= scale
        t = {"stay": 1.0 - alpha, "g2u": alpha, "u2g": u2g, "u2x": u2x,
             "u2u": np.maximum(0.0, 1.0 - g * u2g - u2x), "x2u": delta, "x2x": 1.0 - delta}
        if tr.transposed:
            t["g2u"], t["u2g"] = t["u2g"], t["g2u"]
            t["u2x"], t["x2u"] = t["x2u"], t["u2x"]
        return t

    def fold(self, r, b, tm) -> np.ndarray:
        """Fold emissions b into the decoder of rows r; returns which rows updated (not zeroed)."""
        g = self.g
        if self.p.decoder == "forward":
            a, started = self.belief[r], self.started[r]
            pred = a.copy()
            s = started
            pred[s, :g] = a[s, :g] * tm["stay"][s, None] + (a[s, g] * tm["u2g"][s])[:, None]
            pred[s, g] = tm["g2u"][s] * a[s, :g].sum(axis=1) + a[s, g] * tm["u2u"][s] + a[s, g + 1] * tm["x2u"][s]
            pred[s, g + 1] = a[s, g] * tm["u2x"][s] + a[s, g + 1] * tm["x2x"][s]
            new = pred * b
            total = new.sum(axis=1)
            ok = total > 0.0
            self.belief[r[ok]] = new[ok] / total[ok, None]
            self.started[r[ok]] = True
            return ok
        with np.errstate(divide="ignore"):
            lb = np.log(b)
            ld = self.log_delta[r]
            lt = {k: np.log(v) for k, v in tm.items()}
        new = ld + lb
        s = self.started[r]
        if s.any():
            d, u, x = ld[s, :g], ld[s, g], ld[s, g + 1]
            from_u = u + lt["u2g"][s]
            stay = d + lt["stay"][s, None]
            goals = np.where(stay >= from_u[:, None], stay, from_u[:, None])
            best = d.max(axis=1) if g else np.full(len(u), -np.inf)
            c_goal, c_u, c_x = best + lt["g2u"][s], u + lt["u2u"][s], x + lt["x2u"][s]
            unk = np.where((c_goal >= c_u) & (c_goal >= c_x), c_goal, np.where(c_u >= c_x, c_u, c_x)) if g else \
                np.where(c_u >= c_x, c_u, c_x)
            irr = np.maximum(u + lt["u2x"][s], x + lt["x2x"][s])
            rows = np.concatenate([goals, unk[:, None], irr[:, None]], axis=1) + lb[s]
            new[s] = rows
        top = new.max(axis=1)
        ok = top > -np.inf
        self.log_delta[r[ok]] = new[ok] - top[ok, None]
        self.started[r[ok]] = True
        return ok

    def probs(self, r) -> np.ndarray:
        if self.p.decoder == "forward":
            return self.belief[r].copy()
        e = np.exp(self.log_delta[r])
        return e / e.sum(axis=1, keepdims=True)

    def state(self, r, probs, has_gaze) -> np.ndarray:
        """The reported state index of each row (GoalEstimator._state_index)."""
        p, g = self.p, self.g
        if p.decoder == "forward":
            map_index = probs.argmax(axis=1)
        else:
            map_index = self.log_delta[r].argmax(axis=1)
        commit = np.where(has_gaze | (p.commit_no_gaze is None), np.nan if p.commit is None else p.commit,
                          np.nan if p.commit_no_gaze is None else p.commit_no_gaze)
        if p.commit is None and p.commit_no_gaze is None:
            return map_index
        k = probs[:, :g].argmax(axis=1)
        top = probs[np.arange(len(r)), k]
        named = top >= commit
        if p.fixation_gate:
            resting, heading = self.gaze_gates(r)
            gate = np.zeros(len(r), bool)
            if p.commit_fixation is not None:
                gate |= (top >= p.commit_fixation) & resting
            if p.commit_heading is not None:
                gate |= (top >= p.commit_heading) & (heading == k)
            named |= has_gaze & gate
        rest = np.where(probs[:, g] >= probs[:, g + 1], g, g + 1)
        out = np.where(named, k, rest)
        return np.where(np.isnan(commit), map_index, out)

    # -- the gaze's motion (fixation.GazeMotion) -----------------------------------------------------
    def follow_gaze(self, r, t, gaze, head) -> None:
        """Push each row's sample into its gaze window (None rows only move the window on)."""
        self.gstart[r] = self._window_start(r, t)
        has = ~np.isnan(gaze[:, 0])
        w = r[has]
        unit = gaze[has] / np.linalg.norm(gaze[has], axis=1, keepdims=True)
        self.gt[w, self.gend[w]] = t[has]
        self.gv[w, self.gend[w]] = unit
        self.gend[w] += 1
        self.head_seen[r] = head

    def _window_start(self, r, t) -> np.ndarray:
        start = self.gstart[r].copy()
        cut = t - self.p.fixation_window - 1e-9
        while True:
            old = (start < self.gend[r]) & (self.gt[r, np.minimum(start, self.K - 1)] <= cut)
            if not old.any():
                return start
            start[old] += 1

    def gaze_gates(self, r) -> tuple[np.ndarray, np.ndarray]:
        """Whether each row's gaze rests (slower than fixation_speed) and the goal it heads for (-1: none)."""
        p = self.p
        resting = np.zeros(len(r), bool)
        heading = np.full(len(r), -1)
        for j, i in enumerate(r):
            a, b = self.gstart[i], self.gend[i]
            if b - a < 2:
                continue
            ts, vs = self.gt[i, a:b], self.gv[i, a:b]
            d = ts - ts[-1]
            n = b - a
            st, stt = d.sum(), (d * d).sum()
            mean = st / n
            var = stt - mean * st
            if var <= 0.0:
                continue
            vel = ((d[:, None] * vs).sum(axis=0) - mean * vs.sum(axis=0)) / var
            resting[j] = math.hypot(*vel) <= p.fixation_speed
            head = self.head_seen[i]
            if np.isnan(head[0]) or not self.g:
                continue
            ahead = vs[-1] + p.fixation_lead * vel
            norm = math.hypot(*ahead)
            if norm <= 1e-12:
                continue
            s = self.gaze_validation(np.array([i]), head[None], (ahead / norm)[None])[0]
            k = int(s.argmax())
            heading[j] = k if s[k] > 0.0 else -1
        return resting, heading

    # -- the loop ------------------------------------------------------------------------------------
    def run(self) -> list[BatchResult]:
        p, N, g, K = self.p, self.N, self.g, self.K
        self.prev = np.full((N, 3), np.nan)
        self.t_hand = np.full(N, np.nan)
        self.smoothed = np.full((N, 3), np.nan)
        self.t_obs = np.full(N, np.nan)
        self.t_update = np.full(N, np.nan)
        self.window = np.zeros((N, max(p.m - 1, 1), g))
        self.whead = np.zeros(N, int)
        self.counts = np.zeros(N, int)
        self.belief = np.zeros((N, g + 2))
        self.belief[:, g] = 1.0
        self.log_delta = np.full((N, g + 2), -np.inf)
        self.log_delta[:, g] = 0.0
        self.started = np.zeros(N, bool)
        if p.fixation_gate:
            self.gt = np.full((N, K + 1), np.inf)
            self.gv = np.zeros((N, K + 1, 3))
            self.gstart = np.zeros(N, int)
            self.gend = np.zeros(N, int)
            self.head_seen = np.full((N, 3), np.nan)
        last_p = np.zeros((N, g + 2))
        last_p[:, g] = 1.0
        everyone = np.arange(N)
        last_s = self.state(everyone, last_p, np.ones(N, bool)) if N else np.zeros(0, int)
        P = np.zeros((N, K, g + 2))
        S = np.zeros((N, K), int)
        U = np.zeros((N, K), bool)
        recent = np.full((N, max(p.smooth, 1)), -1)
        for k in range(K):
            r = np.flatnonzero(k < self.lengths)
            t = self.t[r, k]
            hand, head, gaze = self.hand[r, k], self.head[r, k].copy(), self.gaze[r, k].copy()
            has_gaze = ~np.isnan(gaze[:, 0]) & ~np.isnan(head[:, 0])
            if p.gaze_off_goals > 0 and g and has_gaze.any():
                s = self.gaze_validation(r, head, gaze)
                best = s.max(axis=1)
                off = has_gaze & (best > 0.0) & (best < math.cos(p.gaze_off_goals))
                head[off], gaze[off] = np.nan, np.nan
                has_gaze &= ~off
            gdt = np.where(np.isnan(self.t_obs[r]), p.gaze_dt, np.clip(t - self.t_obs[r], 0.0, _MAX_DT))
            self.t_obs[r] = t
            kg = p.kappa_gaze * gdt / p.gaze_dt if p.gaze_dt > 0 else np.full(len(r), p.kappa_gaze)
            if p.fixation_gate:
                self.follow_gaze(r, t, np.where(has_gaze[:, None], gaze, np.nan), head)
            seen = ~np.isnan(hand[:, 0])
            self.smoothed[r[~seen]] = np.nan
            dt = np.where(seen & ~np.isnan(self.t_hand[r]), np.clip(t - self.t_hand[r], 0.0, _MAX_DT), 0.0)
            self.t_hand[r[seen]] = t[seen]
            point = hand.copy()
            if p.hand_tau > 0:
                sm = self.smoothed[r]
                fresh = seen & np.isnan(sm[:, 0])
                cont = seen & ~fresh
                w = 1.0 - np.exp(-dt[cont] / p.hand_tau)
                sm[cont] = sm[cont] + w[:, None] * (hand[cont] - sm[cont])
                sm[fresh] = hand[fresh]
                self.smoothed[r[seen]] = sm[seen]
                point[seen] = sm[seen]
            prev = self.prev[r]
            no_prev = seen & np.isnan(prev[:, 0])
            self.prev[r[no_prev]] = point[no_prev]
            moved = seen & ~no_prev & (np.linalg.norm(point - prev, axis=1) > p.min_step)
            ok = np.zeros(len(r), bool)
            phi_all = np.zeros(len(r))
            b_rows, upd = [], np.zeros(len(r), bool)
            # the hand moved: a motion update
            mv = np.flatnonzero(moved)
            if mv.size:
                rr = r[mv]
                m = self.motion_validation(rr, prev[mv], point[mv])
                s = self.gaze_validation(rr, head[mv], gaze[mv])
                self.prev[rr] = point[mv]
                v = m * s
                phi = self.push(rr, v)
                if p.emission == "paper":
                    b = emission(v, phi, p.phi_threshold)
                else:
                    extra = self.near(rr, point[mv], p.kappa_near) if p.kappa_near > 0 else np.zeros((mv.size, g))
                    b = self.likelihood(m, s, phi, kg[mv], extra)
                b_rows.append((mv, b, phi))
            # the hand is still, lost or new: a gaze or dwell update, or nothing
            if p.emission == "likelihood" and g:
                still = np.flatnonzero(~moved)
                dwell = np.zeros((still.size, g))
                if p.dwell > 0:
                    cand = seen[still]
                    if cand.any():
                        dwell[cand] = self.near(r[still[cand]], point[still[cand]], p.dwell * dt[still[cand]])
                has_dwell = dwell.any(axis=1)
                go = (p.gaze_updates & has_gaze[still]) | has_dwell
                st = still[go]
                if st.size:
                    use_gaze = p.gaze_updates & has_gaze[st]
                    s = np.where(use_gaze[:, None], self.gaze_validation(r[st], head[st], gaze[st]), 1.0)
                    v = np.where(use_gaze[:, None], s, (dwell[go] > 0.0).astype(float))
                    phi = self.push(r[st], v)
                    b = self.likelihood(np.ones_like(s), s, phi, kg[st], dwell[go])
                    b_rows.append((st, b, phi))
            for rows, b, phi in b_rows:
                rr = r[rows]
                if p.transition_dt > 0:
                    tu = self.t_update[rr]
                    tdt = np.where(np.isnan(tu), p.transition_dt, np.clip(t[rows] - tu, 0.0, _MAX_DT))
                    # as the estimator: Python's round (numpy's can differ in the last digit)
                    scale = np.array([round(x, 6) for x in (tdt / p.transition_dt).tolist()])
                else:
                    scale = np.ones(len(rr))
                ok_rows = self.fold(rr, b, self.terms(scale))
                self.t_update[rr[ok_rows]] = t[rows][ok_rows]
                ok[rows] = ok_rows
                upd[rows] = True
                phi_all[rows] = phi
            done = np.flatnonzero(ok)
            if done.size:
                probs = self.probs(r[done])
                last_p[r[done]] = probs
                last_s[r[done]] = self.state(r[done], probs, has_gaze[done])
            P[r, k] = last_p[r]
            U[r, k] = ok
            state = last_s[r]
            if p.smooth:
                state = self.smoothed_state(r, state, recent)
            S[r, k] = state
        labels = [(*ids, "unknown", "irrational") for ids in self.ids]
        return [BatchResult(labels[i], P[i, : self.lengths[i]], S[i, : self.lengths[i]], U[i, : self.lengths[i]])
                for i in range(N)]

    def smoothed_state(self, r, state, recent) -> np.ndarray:
        """The most frequent of each row's last ``smooth`` states, ties to the latest (GoalEstimator._smooth)."""
        recent[r, :-1] = recent[r, 1:]
        recent[r, -1] = state
        out = state.copy()
        window = recent[r]
        for j in range(len(r)):
            seen = window[j][window[j] >= 0].tolist()
            out[j] = max(set(seen), key=lambda st: (seen.count(st), len(seen) - seen[::-1].index(st)))
        return out
