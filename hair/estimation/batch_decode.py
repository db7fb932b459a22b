"""The decoding half of the lockstep batch (:mod:`hair.estimation.batch`): the transition terms of each
trace's time step, the forward filter and Viterbi over the trace axis, the reported state with the
commitment thresholds and gaze gates, the smoothing. A mixin of the batch's lockstep: it reads and writes
the lockstep's arrays (``belief``, ``log_delta``, ``started``, the gaze window), one row per trace."""

from __future__ import annotations

import numpy as np

__all__ = ["LockstepDecoding"]


class LockstepDecoding:
    """Decoders and state rules of :class:`GoalEstimator`, vectorised over the rows (traces) ``r``."""

    def terms(self, r, k: np.ndarray) -> dict[str, np.ndarray]:
        """The transition terms of each row for its time scale k (hmm._Terms, vectorised); the
        unknown-to-goal term per goal (0 for padding goals)."""
        tr, gn = self.p.transition, self.gn[r]
        alpha = np.full(k.shape, tr.alpha)
        delta = np.full(k.shape, tr.delta)
        u2g = self.beta_each[r].copy()
        u2x = np.full(k.shape, tr.gamma)
        scaled = k != 1.0
        if scaled.any():
            ks = k[scaled]
            alpha[scaled] = 1.0 - (1.0 - tr.alpha) ** ks
            delta[scaled] = 1.0 - (1.0 - tr.delta) ** ks
            out = gn[scaled] * u2g[scaled] + tr.gamma
            pos = out > 0.0
            scale = np.where(pos, (1.0 - (1.0 - np.minimum(out, 1.0)) ** ks) / np.where(pos, out, 1.0), 1.0)
            u2g[scaled] *= scale
            u2x[scaled] *= scale
        t = {"stay": 1.0 - alpha, "g2u": alpha, "u2g": u2g, "u2x": u2x,
             "u2u": np.maximum(0.0, 1.0 - gn * u2g - u2x), "x2u": delta, "x2x": 1.0 - delta}
        if tr.transposed:
            t["g2u"], t["u2g"] = t["u2g"], t["g2u"]
            t["u2x"], t["x2u"] = t["x2u"], t["u2x"]
        t["u2g"] = np.where(self.real[r], t["u2g"][:, None], 0.0)
        return t

    def fold(self, r, b, tm) -> np.ndarray:
        """Fold emissions b into the decoder of rows r; returns which rows updated (not zeroed)."""
        G, started = self.G, self.started[r]
        if self.p.decoder == "forward":
            a = self.belief[r]
            pred = np.empty_like(a)
            pred[:, :G] = a[:, :G] * tm["stay"][:, None] + a[:, G:G + 1] * tm["u2g"]
            pred[:, G] = tm["g2u"] * a[:, :G].sum(axis=1) + a[:, G] * tm["u2u"] + a[:, G + 1] * tm["x2u"]
            pred[:, G + 1] = a[:, G] * tm["u2x"] + a[:, G + 1] * tm["x2x"]
            new = np.where(started[:, None], pred, a) * b
            total = new.sum(axis=1)
            ok = total > 0.0
            self.belief[r[ok]] = new[ok] / total[ok, None]
            self.started[r[ok]] = True
            return ok
        with np.errstate(divide="ignore"):
            lb = np.log(b)
            lt = {k: np.log(v) for k, v in tm.items()}
        ld = self.log_delta[r]
        d, u, x = ld[:, :G], ld[:, G], ld[:, G + 1]
        from_u = u[:, None] + lt["u2g"]
        stay = d + lt["stay"][:, None]
        goals = np.where(stay >= from_u, stay, from_u)
        best = d.max(axis=1)
        c_goal, c_u, c_x = best + lt["g2u"], u + lt["u2u"], x + lt["x2u"]
        unk = np.where((c_goal >= c_u) & (c_goal >= c_x), c_goal, np.where(c_u >= c_x, c_u, c_x))
        irr = np.maximum(u + lt["u2x"], x + lt["x2x"])
        moved = np.concatenate([goals, unk[:, None], irr[:, None]], axis=1)
        new = np.where(started[:, None], moved, ld) + lb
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
        """The reported state index of each row (GoalEstimator._state_index; G: unknown, G + 1: irrational)."""
        p, G = self.p, self.G
        map_index = (probs if p.decoder == "forward" else self.log_delta[r]).argmax(axis=1)
        if p.commit is None and p.commit_no_gaze is None:
            return map_index
        commit = np.where(has_gaze | (p.commit_no_gaze is None), np.nan if p.commit is None else p.commit,
                          np.nan if p.commit_no_gaze is None else p.commit_no_gaze)
        k = probs[:, :G].argmax(axis=1)
        top = probs[np.arange(len(r)), k]
        named = top >= commit
        if p.fixation_gate:  # the gates can name only a row with a gaze, not yet named, above a lower threshold
            low = min(x for x in (p.commit_fixation, p.commit_heading) if x is not None)
            ask = np.flatnonzero(has_gaze & ~named & (top >= low))
            if ask.size:
                resting, heading = self.gaze_gates(r[ask])
                gate = np.zeros(ask.size, bool)
                if p.commit_fixation is not None:
                    gate |= (top[ask] >= p.commit_fixation) & resting
                if p.commit_heading is not None:
                    gate |= (top[ask] >= p.commit_heading) & (heading == k[ask])
                named[ask] |= gate
        out = np.where(named, k, np.where(probs[:, G] >= probs[:, G + 1], G, G + 1))
        return np.where(np.isnan(commit), map_index, out)

    # -- the gaze's motion (fixation.GazeMotion) -----------------------------------------------------
    def follow_gaze(self, r, t, gaze, head) -> None:
        """Push each row's sample into its gaze window (rows without a gaze only move the window on)."""
        cut = t - self.p.fixation_window - 1e-9
        start = self.gstart[r]
        while True:
            old = (start < self.gend[r]) & (self.gt[r, np.minimum(start, self.K)] <= cut)
            if not old.any():
                break
            start = start + old
        self.gstart[r] = start
        has = ~np.isnan(gaze[:, 0])
        w = r[has]
        self.gt[w, self.gend[w]] = t[has]
        self.gv[w, self.gend[w]] = gaze[has] / np.sqrt((gaze[has] ** 2).sum(axis=1))[:, None]
        self.gend[w] += 1
        self.head_seen[r] = head

    def gaze_gates(self, r) -> tuple[np.ndarray, np.ndarray]:
        """Whether each row's gaze rests (slower than fixation_speed) and the goal it heads for (-1: none):
        the least-squares slope of the unit gaze over the window (GazeMotion), for every row at once."""
        p = self.p
        a, b = self.gstart[r], self.gend[r]
        n = b - a
        W = max(int(n.max()), 2) if len(r) else 2
        idx = a[:, None] + np.arange(W)[None, :]
        inside = idx < b[:, None]
        idx = np.minimum(idx, self.K)
        ts = self.gt[r[:, None], idx]
        vs = self.gv[r[:, None], idx]
        last = np.maximum(b - 1, 0)
        with np.errstate(invalid="ignore"):  # inf - inf beyond the window, masked
            d = np.where(inside, ts - self.gt[r, last][:, None], 0.0)
        vs = np.where(inside[:, :, None], vs, 0.0)
        nn = np.maximum(n, 1)
        st, stt = d.sum(axis=1), (d * d).sum(axis=1)
        mean = st / nn
        var = stt - mean * st
        good = (n >= 2) & (var > 0.0)
        vel = ((d[:, :, None] * vs).sum(axis=1) - mean[:, None] * vs.sum(axis=1)) / np.where(good, var, 1.0)[:, None]
        resting = good & (np.sqrt((vel * vel).sum(axis=1)) <= p.fixation_speed)
        ahead = self.gv[r, last] + p.fixation_lead * vel
        norm = np.sqrt((ahead * ahead).sum(axis=1))
        head = self.head_seen[r]
        ok = good & (norm > 1e-12) & ~np.isnan(head[:, 0])
        s = self.gaze_validation(r, head, ahead / np.where(norm > 1e-12, norm, 1.0)[:, None])
        k = s.argmax(axis=1)
        heading = np.where(ok & (s[np.arange(len(r)), k] > 0.0), k, -1)
        return resting, heading

    def smoothed_state(self, r, state, recent) -> np.ndarray:
        """The most frequent of each row's last ``smooth`` states, ties to the latest (GoalEstimator._smooth)."""
        recent[r, :-1] = recent[r, 1:]
        recent[r, -1] = state
        window = recent[r]  # (rows, k), -1 for not yet
        labels = self.G + 2
        onehot = (window[:, :, None] == np.arange(labels)[None, None, :])
        count = onehot.sum(axis=1)
        latest = np.where(onehot, np.arange(window.shape[1])[None, :, None], -1).max(axis=1)
        return (count * (window.shape[1] + 1) + latest).argmax(axis=1)
