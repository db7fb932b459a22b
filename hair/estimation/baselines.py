"""Peer goal estimators, for comparison with the HAIR HMM on the same reaches.

Each gives a posterior over the goals for every sample of a trace (shape (n, g)); a peer *commits* to
its top goal once that posterior passes a threshold (:func:`commit`), so it too can say "don't know".
All are numpy only, like the rest of hair.estimation.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hair.errors import InvalidInputError
from hair.types import NAN_POINT, UNKNOWN, Goal, Observation

__all__ = ["PEERS", "AngleFilter", "CostInference", "GazeOnly", "NearestGoal", "commit"]


def _arrays(observations: Sequence[Observation]):
    """Hand (n, 3; NaN where lost), head and gaze (n, 3; NaN where missing), times (n,)."""
    hand = np.array([NAN_POINT if o.hand is None else o.hand for o in observations], float).reshape(-1, 3)
    head = np.array([NAN_POINT if o.head is None else o.head for o in observations], float).reshape(-1, 3)
    gaze = np.array([NAN_POINT if o.gaze is None else o.gaze for o in observations], float).reshape(-1, 3)
    t = np.array([o.t for o in observations])
    return t, hand, head, gaze


def _hold_last(x: np.ndarray) -> np.ndarray:
    """Forward-fill rows of NaN (a lost hand keeps its last position); leading NaN rows stay NaN."""
    x = x.copy()
    for k in range(1, len(x)):
        if np.isnan(x[k, 0]):
            x[k] = x[k - 1]
    return x


def _low_pass(t: np.ndarray, hand: np.ndarray, tau: float) -> np.ndarray:
    """First-order low-pass of the hand samples with time constant ``tau`` [s] (0: unchanged); it
    restarts after each tracking loss (NaN rows stay NaN), like the ``hair`` preset's ``hand_tau``."""
    if tau <= 0.0:
        return hand
    out = hand.copy()
    state, last_t = None, 0.0
    for k in range(len(t)):
        if np.isnan(hand[k, 0]):
            state = None
            continue
        if state is None:
            state = hand[k].copy()
        else:
            state = state + (1.0 - math.exp(-max(t[k] - last_t, 0.0) / tau)) * (hand[k] - state)
        out[k], last_t = state, t[k]
    return out


def _softmax(logits: np.ndarray) -> np.ndarray:
    z = logits - logits.max(axis=1, keepdims=True)
    e = np.exp(z)
    return e / e.sum(axis=1, keepdims=True)


def _positive(name: str, value: float, allow_zero: bool = False) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and (value > 0 or (allow_zero and value == 0))):
        raise InvalidInputError(f"{name} must be a finite number {'>=' if allow_zero else '>'} 0, got {value!r}")


@dataclass(frozen=True)
class CostInference:
    """Bayesian goal inference from path cost (Dragan & Srinivasa, "Formalizing assistive teleoperation",
    RSS 2012 / "A policy-blending formalism for shared control", IJRR 2013):

        P(G | ξ_S→Q) ∝ exp(-β [C(ξ_S→Q) + V_G(Q)]) / exp(-β V_G(S)) · P(G)

    with the cost C the length of the hand's path so far, V_G the optimal cost to go (the straight-line
    distance to G), S the first hand sample and a uniform prior. β [1/m] is the rationality constant;
    ``hand_tau`` [s] low-passes the hand samples first (0: raw), as the ``hair`` preset may.
    """

    beta: float = 20.0
    hand_tau: float = 0.0
    name: str = "cost_inference"

    def __post_init__(self) -> None:
        _positive("beta", self.beta)
        _positive("hand_tau", self.hand_tau, allow_zero=True)

    def posteriors(self, goals: Sequence[Goal], observations: Sequence[Observation]) -> np.ndarray:
        t, hand, _, _ = _arrays(observations)
        pos = np.array([g.position for g in goals])
        hand = _hold_last(_low_pass(t, hand, self.hand_tau))
        valid = ~np.isnan(hand[:, 0])
        if not valid.any():
            return np.full((len(hand), len(goals)), 1.0 / len(goals))
        first = int(np.argmax(valid))
        hand[:first] = hand[first]
        steps = np.r_[0.0, np.linalg.norm(np.diff(hand, axis=0), axis=1)]
        cost = np.cumsum(steps)[:, None]  # C(ξ_S→Q), common to every goal
        v_s = np.linalg.norm(hand[first] - pos, axis=1)[None, :]
        v_q = np.linalg.norm(hand[:, None, :] - pos[None], axis=2)
        return _softmax(-self.beta * (cost + v_q - v_s))


@dataclass(frozen=True)
class AngleFilter:
    """Recursive Bayesian goal inference on the angle between the hand's velocity and each goal's
    direction, with a sticky goal transition (in the manner of Jain & Argall, "Probabilistic human
    intent recognition for shared autonomy in assistive robotics", THRI 2019):

        b_t(G) ∝ P(u_t | G) Σ_G' T(G' → G) b_{t-1}(G'),  P(u | G) ∝ exp(κ cos θ_G),

    T keeps the goal with 1 - ε and spreads ε over the others. With ``gaze``, the HMD's forward axis adds
    a factor exp(κ_g cos ψ_G) for the angle ψ_G between gaze and goal. Samples slower than ``min_speed``
    [m/s] carry no velocity evidence; a sample with no evidence at all (a resting hand, no gaze) leaves
    the belief as it is instead of letting the transition wash it out. ``hand_tau`` [s] low-passes the
    hand samples first (0: raw).
    """

    kappa: float = 3.0
    switch: float = 0.02
    gaze: bool = False
    kappa_gaze: float = 3.0
    min_speed: float = 0.05
    hand_tau: float = 0.0
    name: str = "angle_filter"

    def __post_init__(self) -> None:
        for field in ("kappa", "kappa_gaze", "min_speed"):
            _positive(field, getattr(self, field))
        _positive("hand_tau", self.hand_tau, allow_zero=True)
        if not 0.0 <= self.switch < 1.0:
            raise InvalidInputError(f"switch must lie in [0, 1), got {self.switch!r}")

    def posteriors(self, goals: Sequence[Goal], observations: Sequence[Observation]) -> np.ndarray:
        t, hand, head, gaze = _arrays(observations)
        hand = _low_pass(t, hand, self.hand_tau)
        pos = np.array([g.position for g in goals])
        n, g = len(t), len(goals)
        loglik = np.zeros((n, g))
        informative = np.zeros(n, dtype=bool)
        prev, prev_t = None, None
        for k in range(n):
            if not np.isnan(hand[k, 0]):
                if prev is not None and t[k] > prev_t:
                    vel = (hand[k] - prev) / (t[k] - prev_t)
                    speed = float(np.linalg.norm(vel))
                    if speed >= self.min_speed:
                        to_goal = pos - hand[k]
                        cos = to_goal @ vel / (np.linalg.norm(to_goal, axis=1) * speed + 1e-12)
                        loglik[k] += self.kappa * cos
                        informative[k] = True
                prev, prev_t = hand[k], t[k]
            if self.gaze and not np.isnan(head[k, 0]):
                to_goal = pos - head[k]
                loglik[k] += self.kappa_gaze * (to_goal @ gaze[k]) / np.linalg.norm(to_goal, axis=1)
                informative[k] = True
        out = np.empty((n, g))
        belief = np.full(g, 1.0 / g)
        stay = 1.0 - self.switch
        move = self.switch / (g - 1) if g > 1 else 0.0
        for k in range(n):
            if informative[k]:
                pred = stay * belief + move * (1.0 - belief)
                post = pred * np.exp(loglik[k] - loglik[k].max())
                belief = post / post.sum()
            out[k] = belief
        return out


@dataclass(frozen=True)
class NearestGoal:
    """The goal nearest the hand: P(G) ∝ exp(-|l - o_G| / τ), τ [m] a softness."""

    tau: float = 0.05
    name: str = "nearest_goal"

    def __post_init__(self) -> None:
        _positive("tau", self.tau)

    def posteriors(self, goals: Sequence[Goal], observations: Sequence[Observation]) -> np.ndarray:
        _, hand, _, _ = _arrays(observations)
        hand = _hold_last(hand)
        pos = np.array([g.position for g in goals])
        d = np.linalg.norm(hand[:, None, :] - pos[None], axis=2)
        d = np.where(np.isnan(d), 0.0, d)  # before the first hand sample: uniform
        return _softmax(-d / self.tau)


@dataclass(frozen=True)
class GazeOnly:
    """The goal closest to the gaze ray: P(G) ∝ exp(κ cos ψ_G); uniform without gaze."""

    kappa: float = 20.0
    name: str = "gaze_only"

    def __post_init__(self) -> None:
        _positive("kappa", self.kappa)

    def posteriors(self, goals: Sequence[Goal], observations: Sequence[Observation]) -> np.ndarray:
        _, _, head, gaze = _arrays(observations)
        pos = np.array([g.position for g in goals])
        to_goal = pos[None] - head[:, None, :]
        cos = np.einsum("ngk,nk->ng", to_goal, gaze) / np.linalg.norm(to_goal, axis=2)
        return _softmax(self.kappa * np.where(np.isnan(cos), 0.0, cos))


def commit(posteriors: np.ndarray, goal_ids: Sequence[str], threshold: float) -> list[str]:
    """Per sample, the top goal if its posterior reaches ``threshold``, else ``"unknown"``."""
    if not 0.0 < threshold <= 1.0:
        raise InvalidInputError(f"threshold must lie in (0, 1], got {threshold!r}")
    top = posteriors.argmax(axis=1)
    sure = posteriors[np.arange(len(top)), top] >= threshold
    return [goal_ids[k] if ok else UNKNOWN for k, ok in zip(top, sure)]


PEERS = {
    "cost_inference": CostInference,
    "angle_filter": AngleFilter,
    "angle_filter_gaze": lambda **kw: AngleFilter(gaze=True, name="angle_filter_gaze", **kw),
    "nearest_goal": NearestGoal,
    "gaze_only": GazeOnly,
}
"""Peer factories by name (keyword arguments are their parameters)."""
