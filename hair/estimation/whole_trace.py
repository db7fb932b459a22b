"""A whole trace through the estimator at once (:meth:`GoalEstimator.run`): vectorised wherever the
recursion allows (the update selection, validation, φ, emissions), equal to updating sample by sample.

A mixin of :class:`~hair.estimation.GoalEstimator`: it uses the estimator's state and its per-sample path
(``update``), and lives apart so the estimator's module holds the online update alone.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from hair.errors import InvalidInputError
from hair.estimation.emission import emission, likelihood_emission, window_means
from hair.estimation.validation import gaze_validation, motion_validation
from hair.types import NAN_POINT, Estimate, Observation

__all__ = ["WholeTrace"]

"""A missing point (head, gaze) in the batched validation."""


def _readonly(a: np.ndarray) -> np.ndarray:
    """``a`` made read-only: an Estimate's arrays are shared, never to be changed in place."""
    a.setflags(write=False)
    return a


class WholeTrace:
    """:meth:`run` and its vectorised parts, for :class:`~hair.estimation.GoalEstimator`."""

    def _validate(self, prev: Sequence, cur: Sequence, head: Sequence, gaze: Sequence) -> tuple[np.ndarray, np.ndarray]:
        """Motion and gaze validation (m, s) for a batch of updates: points in as sequences of n (x, y, z),
        each of shape (n, g) out; v = m ⊙ s."""
        goals = self._positions
        m = motion_validation(np.asarray(prev, float), np.asarray(cur, float), goals, self.params.validation)
        return m, gaze_validation(np.asarray(head, float), np.asarray(gaze, float), goals)

    def run(self, observations: Sequence[Observation]) -> list[Estimate]:
        """Fold in a whole trace; equal to ``[self.update(o) for o in observations]``, but vectorised
        wherever the recursion allows (validation, φ, emissions, probabilities)."""
        obs = list(observations)
        for o in obs:
            if not isinstance(o, Observation):
                raise InvalidInputError(f"run expects Observations, got {o!r}")
        p = self.params
        if (p.gaze_updates or p.dwell > 0 or p.hand_tau > 0 or p.gaze_dt > 0 or p.transition_dt > 0
                or p.fixation_gate or p.gaze_off_goals > 0 or p.kappa_dir > 0 or p.kappa_origin > 0):
            # Which samples update depends on the gaze, the dwell and the hand filter (and the state on the
            # gaze's recent speed), and the direction evidence on the hand's recent path: the online path
            # decides.
            return [self.update(o) for o in obs]
        upd, prevs, curs = self._select_updates(obs)
        if not upd:
            return [self._smooth(self._stand(o.t)) for o in obs]
        heads = [NAN_POINT if obs[i].head is None else obs[i].head for i in upd]
        gazes = [NAN_POINT if obs[i].gaze is None else obs[i].gaze for i in upd]
        m, s = self._validate(prevs, curs, heads, gazes)
        v = _readonly(m * s)
        phi = self._push_batch(v)
        b_arr = self._emissions(m, s, v, phi, curs)
        arr, ok = self._decode(b_arr)
        states = arr.argmax(axis=1).tolist()  # lowest index on ties, as map_state
        if self.params.commit is not None:
            seen = [not np.isnan(gz[0]) for gz in np.asarray(gazes, float).reshape(-1, 3)]
            states = [self._state_index(row, k, gz) for row, k, gz in zip(arr.tolist(), states, seen)]
        out = self._assemble(obs, upd, _readonly(arr), states, ok, v, phi)
        return [self._smooth(e) for e in out] if self.params.smooth else out

    def _emissions(self, m: np.ndarray, s: np.ndarray, v: np.ndarray, phi: np.ndarray, curs) -> np.ndarray:
        """The emission of each update of :meth:`run` (shape (n, g + 2))."""
        p = self.params
        if p.emission == "paper":
            return emission(v, phi, p.phi_threshold)
        extra = None
        if p.kappa_near > 0 and len(self._points):
            d = np.linalg.norm(np.asarray(curs, float)[:, None, :] - self._positions[None], axis=2)
            ordered = np.sort(d, axis=1)
            second = ordered[:, 1:2] if d.shape[1] > 1 else np.full_like(ordered[:, :1], np.inf)
            at = (d == ordered[:, :1]) & (d < p.near_m) & (d <= p.near_ratio * second)
            extra = np.where(at, p.kappa_near, 0.0)
        return likelihood_emission(m, s, phi, p.phi_threshold, p.kappa, p.kappa_gaze, p.unknown_margin, extra,
                                   p.unknown_floor, p.gaze_cone)

    def _decode(self, b_arr: np.ndarray) -> tuple[np.ndarray, list[bool]]:
        """The decoders over the emissions of :meth:`run`: the belief after each (n, g + 2) and whether
        it updated."""
        with np.errstate(divide="ignore"):
            log_b = np.log(b_arr).tolist()
        n, width = b_arr.shape
        trace: list[list[float]] = []
        ok = self._viterbi.steps(log_b, trace)
        if self._forward is not None:
            trace = []
            for k, row in enumerate(b_arr.tolist()):
                ok[k] = self._forward.step(row)
                trace.append(self._forward.belief)
        arr = np.array(trace).reshape(n, width)
        if self._forward is None:
            arr = np.exp(arr)  # log δ is normalised to max 0 after every update
            arr /= arr.sum(axis=1, keepdims=True)
        return arr, ok

    def _assemble(self, obs: list[Observation], upd: list[int], probs: np.ndarray, states: list[int],
                  ok: list[bool], v: np.ndarray, phi: np.ndarray) -> list[Estimate]:
        """The Estimates of :meth:`run`: each update's belief, the last one standing between updates."""
        labels = self._labels
        out: list[Estimate] = []
        marks = dict(zip(upd, range(len(upd))))
        last = self._last
        for i, o in enumerate(obs):
            k = marks.get(i)
            if k is None:
                out.append(Estimate(o.t, last.probs, last.goal_ids, last.state, False, last.validation, last.phi))
            elif ok[k]:
                last = Estimate(o.t, probs[k], self._ids, labels[states[k]], True, v[k], float(phi[k]))
                out.append(last)
            else:
                last = Estimate(o.t, last.probs, self._ids, last.state, False, v[k], float(phi[k]))
                out.append(last)
        self._last = last
        return out

    def _select_updates(self, obs: list[Observation]) -> tuple[list[int], np.ndarray, np.ndarray]:
        """Indices of the samples that update, with l' and l for each (shapes (n, 3)); advances l'."""
        hands = np.array([NAN_POINT if o.hand is None else o.hand for o in obs], dtype=float).reshape(-1, 3)
        valid = np.flatnonzero(~np.isnan(hands[:, 0]))
        if valid.size == 0:
            return [], hands[:0], hands[:0]
        seq = hands[valid]
        if self._prev is not None:
            seq = np.concatenate([np.array([self._prev]), seq])
            idx = valid
        else:
            idx = valid[1:]
        min_step = self.params.min_step
        if min_step == 0.0:
            # l' only moves on an update, but a sample with r = 0 sits on l' anyway: l' is simply the
            # previous valid sample, and the selection is vectorised.
            moved = np.flatnonzero(np.linalg.norm(np.diff(seq, axis=0), axis=1) > 0.0)
            self._prev = tuple(seq[-1].tolist())
            return idx[moved].tolist(), seq[moved], seq[moved + 1]
        rows = seq.tolist()
        prev = rows[0]
        picked: list[int] = []
        for k, hand in enumerate(rows[1:]):
            if math.hypot(hand[0] - prev[0], hand[1] - prev[1], hand[2] - prev[2]) > min_step:
                picked.append(k)
                prev = hand
        self._prev = tuple(prev)
        if not picked:
            return [], seq[:0], seq[:0]
        pk = np.array(picked, dtype=int)
        # l' of each picked update is the previous picked hand (or the starting l').
        starts = np.concatenate([[0], pk[:-1] + 1]).astype(int)
        return idx[pk].tolist(), seq[starts], seq[pk + 1]

    def _push_batch(self, v: np.ndarray) -> np.ndarray:
        """:meth:`_push` for a batch of vectors v (n, g); returns φ for each, shape (n,)."""
        n, g = v.shape
        m = self.params.m
        if g == 0:
            return np.zeros(n)
        history = np.zeros((m - 1, g))
        if self._window:
            history[m - 1 - len(self._window) :] = np.array(list(self._window))
        means = window_means(history, np.array(self._counts), v, m)
        phi = means.max(axis=1) if self.params.phi_mode == "max" else means.mean(axis=1)
        if m > 1:
            self._window.extend(v[-(m - 1) :].tolist())
            self._counts = np.minimum(np.array(self._counts) + n, m - 1).tolist()
        return phi
