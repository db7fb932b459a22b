"""Emission vectors B from validation vectors v, and the rationality indicator φ (docs/design.md, steps 5-6).

Batched forms take v of shape (n, g) and return shape (n, g + 2) in the state order goals, unknown,
irrational; ``*_one`` forms do one update on Python floats, for the online path.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

__all__ = [
    "emission",
    "emission_one",
    "likelihood_emission",
    "likelihood_emission_one",
    "log_list",
    "margin",
]

_TANH_01 = math.tanh(0.1)
_NEG_INF = -math.inf


def margin(v: np.ndarray) -> np.ndarray:
    """Δ: largest minus second-largest entry of each row of v (Δ = v_1 when g = 1). Shape (n,)."""
    n, g = v.shape
    if g == 0:
        return np.zeros(n)
    if g == 1:
        return v[:, 0].copy()
    top2 = np.partition(v, g - 2, axis=1)[:, g - 2 :]
    return top2[:, 1] - top2[:, 0]


def emission(v: np.ndarray, phi: np.ndarray, threshold: float = 0.5) -> np.ndarray:
    """Normalised emission B for each update.

    If φ > threshold: B = ζ[tanh(v), tanh(1 - Δ), 0]; else B = ζ[0, .., 0, tanh(0.1), tanh(1 - φ)].
    ζ is never 0: in the first branch either some v_j > 0 or Δ = 0.

    Args:
        v: Validation vectors. Shape (n, g).
        phi: Rationality indicator φ of each update. Shape (n,).
        threshold: φ above which the worker counts as moving towards some goal (paper: 0.5).

    Returns:
        B, rows summing to 1. Shape (n, g + 2).
    """
    n, g = v.shape
    rational = phi > threshold
    b = np.zeros((n, g + 2))
    b[:, :g] = np.where(rational[:, None], np.tanh(v), 0.0)
    b[:, g] = np.where(rational, np.tanh(1.0 - margin(v)), _TANH_01)
    b[:, g + 1] = np.where(rational, 0.0, np.tanh(1.0 - phi))
    return b / b.sum(axis=1, keepdims=True)


def emission_one(v: Sequence[float], phi: float, threshold: float = 0.5) -> list[float]:
    """:func:`emission` for one update."""
    g = len(v)
    if phi > threshold:
        if g >= 2:
            a, b = sorted(v)[-2:]
            delta = b - a
        else:
            delta = v[0] if g else 0.0
        raw = [math.tanh(x) for x in v]
        raw.append(math.tanh(1.0 - delta))
        raw.append(0.0)
    else:
        raw = [0.0] * g
        raw.append(_TANH_01)
        raw.append(math.tanh(1.0 - phi))
    total = sum(raw)  # ζ = 1 / total
    return [x / total for x in raw]


def likelihood_emission(m: np.ndarray, s: np.ndarray, phi: np.ndarray, threshold: float, kappa: float,
                        kappa_gaze: float, unknown_margin: float, extra: np.ndarray | None = None,
                        unknown_floor: float = math.inf, gaze_cone: float = 0.0) -> np.ndarray:
    """The ``likelihood`` emission (preset ``hair``): sharper evidence than tanh(v), in log space.

    If φ > threshold: log B_j = κ (m_j - 1) + κ_g (s_j - 1) for each goal and log B_? = max_j log B_j -
    min(gap, margin), gap the lead of the best goal over the second (``margin`` for one goal): an update
    that cannot tell the two best goals apart leaves unknown as likely as either (the log-space analogue
    of the paper's tanh(1 - Δ)); a clear one favours the best goal by up to ``margin`` nats. log B_x =
    -inf. Otherwise the paper's second branch. ``extra`` (shape (n, g)) adds further log-evidence per
    goal (the proximity term of preset ``hair``). ``unknown_floor`` [nats] keeps log B_? at least at
    -unknown_floor: when even the best goal fits the update badly (the gaze points at none of them),
    unknown stays likely. ``gaze_cone`` [rad] (0: off) makes unknown at least as likely as a goal that
    fits the motion as well as the best one and lies ``gaze_cone`` off the gaze: log B_? >= max_j κ (m_j -
    1) + κ_g (cos(gaze_cone) - 1), for rows whose s is not all 1 (they have a gaze). A gaze that rests
    between goals, or sweeps past one, then names none. Rows are normalised. Shapes as :func:`emission`.
    """
    n, g = m.shape
    rational = phi > threshold
    with np.errstate(divide="ignore"):
        paper = np.log(emission(m * s, phi, threshold))
    logb = np.full((n, g + 2), -np.inf)
    if g:
        goal = kappa * (m - 1.0) + kappa_gaze * (s - 1.0)
        if extra is not None:
            goal = goal + extra
        logb[:, :g] = goal
        gap = margin(goal) if g > 1 else np.full(n, unknown_margin)
        logb[:, g] = np.maximum(goal.max(axis=1) - np.minimum(gap, unknown_margin), -unknown_floor)
        if gaze_cone > 0:
            cone = kappa * (m.max(axis=1) - 1.0) + kappa_gaze * (math.cos(gaze_cone) - 1.0)
            logb[:, g] = np.where((s != 1.0).any(axis=1), np.maximum(logb[:, g], cone), logb[:, g])
    logb = np.where(rational[:, None], logb, paper)
    logb -= logb.max(axis=1, keepdims=True)
    b = np.exp(logb)
    return b / b.sum(axis=1, keepdims=True)


def likelihood_emission_one(m: Sequence[float], s: Sequence[float], phi: float, threshold: float, kappa: float,
                            kappa_gaze: float, unknown_margin: float, extra: Sequence[float] | None = None,
                            unknown_floor: float = math.inf, gaze_cone: float = 0.0) -> list[float]:
    """:func:`likelihood_emission` for one update."""
    g = len(m)
    if not (phi > threshold) or g == 0:
        return emission_one([a * b for a, b in zip(m, s)], phi, threshold)
    goal = [kappa * (a - 1.0) + kappa_gaze * (b - 1.0) for a, b in zip(m, s)]
    if extra is not None:
        goal = [x + e for x, e in zip(goal, extra)]
    top = max(goal)
    gap = top - sorted(goal)[-2] if g > 1 else unknown_margin
    unknown = max(top - min(gap, unknown_margin), -unknown_floor)
    if gaze_cone > 0 and any(b != 1.0 for b in s):
        unknown = max(unknown, kappa * (max(m) - 1.0) + kappa_gaze * (math.cos(gaze_cone) - 1.0))
    ref = max(top, unknown)  # the floor can lift unknown far above every goal (a gaze far off them all)
    raw = [math.exp(x - ref) for x in goal]
    raw.append(math.exp(unknown - ref))
    raw.append(0.0)
    total = sum(raw)
    return [x / total for x in raw]


def log_list(p: Sequence[float]) -> list[float]:
    """Element-wise log with log(0) = -inf."""
    return [math.log(x) if x > 0.0 else _NEG_INF for x in p]
