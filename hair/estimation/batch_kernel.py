"""The batch estimator's recursion compiled: one trace, sample by sample, as ``GoalEstimator.update`` runs
it, in numba (:mod:`hair.estimation.batch` calls :func:`run_trace` once per trace).

Each step mirrors the per-sample path's (its name in brackets): the gaze input and the gaze read as none
when it points off every goal [``_gaze_input``, ``_off_goals``], the hand's low-pass and the update
selection [``_hand_step``], the at-goal evidence [``_near_evidence``], the φ window [``_push``], the
emission and the decoders' step [``_fold_one``]; the model's pieces are in :mod:`hair.estimation.compiled`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hair.estimation.compiled import (
    DIR_WINDOW,
    DWELL,
    DWELL_SPEED,
    FIRST_TRANSITION,
    FIXATION_GATE,
    FLOATS,
    GAZE_DT,
    GAZE_OFF_GOALS,
    GAZE_UPDATES,
    HAND_TAU,
    INTS,
    KAPPA_DIR,
    KAPPA_GAZE,
    KAPPA_NEAR,
    KAPPA_ORIGIN,
    LIKELIHOOD,
    MIN_STEP,
    PHI_MEAN,
    PHI_THRESHOLD,
    SMOOTH,
    SPHERE,
    TRANSITION_DT,
    VITERBI,
    M,
    direction,
    follow_gaze,
    forward,
    gaze_validation,
    likelihood_emission,
    mode_state,
    motion_validation,
    nearest,
    origin_evidence,
    paper_emission,
    state,
    terms,
    viterbi,
)
from hair.estimation.params import MAX_DWELL_DT_S as _MAX_DT  # dwell, gaze, transition steps: capped
from hair.estimation.params import SPEED_BASELINE_S  # dwell_speed's baseline

__all__ = ["FLOATS", "INTS", "parameters", "run_trace"]



T_HAND, T_OBS, T_UPDATE = range(3)  # the clock array: the last hand sample, the last sample, the last update
STARTED, WHEAD, COUNTS = range(3)  # the counters: decoders started, the φ window's head and fill


@njit(cache=True)
def _gaze_step(tk, head, gaze, goals, f, flags, s, clock, gaze_state):
    """s for this sample's gaze (1 for every goal without one, or one that points off every goal), its
    weight kappa_gaze over the time since the last sample, and the gaze window moved on; (has_gaze, kg)."""
    has_gaze = not math.isnan(gaze[0])
    s[:] = 1.0
    if has_gaze:
        gaze_validation(goals, head, gaze, s)
        if f[GAZE_OFF_GOALS] > 0 and 0.0 < s.max() < math.cos(f[GAZE_OFF_GOALS]):
            has_gaze = False
            s[:] = 1.0
    gdt = f[GAZE_DT] if math.isnan(clock[T_OBS]) else min(max(tk - clock[T_OBS], 0.0), _MAX_DT)
    clock[T_OBS] = tk
    kg = f[KAPPA_GAZE] * gdt / f[GAZE_DT] if f[GAZE_DT] > 0 else f[KAPPA_GAZE]
    if flags[FIXATION_GATE] and has_gaze:
        gt, gv, gwin, head_seen, _, _ = gaze_state
        follow_gaze(gt, gv, gwin, tk, gaze, f)
        head_seen[:] = head
    return has_gaze, kg


@njit(cache=True)
def _hand_step(tk, hand, f, clock, prev, low_passed, point, old):
    """The hand point (low-passed) into ``point``, l' before it into ``old``; (seen, dt since the last hand
    sample, whether it moved beyond min_step)."""
    seen = not math.isnan(hand[0])
    dt = min(max(tk - clock[T_HAND], 0.0), _MAX_DT) if (seen and not math.isnan(clock[T_HAND])) else 0.0
    point[:] = hand
    if seen:
        clock[T_HAND] = tk
        if f[HAND_TAU] > 0 and not math.isnan(low_passed[0]):
            w = 1.0 - math.exp(-dt / f[HAND_TAU])
            for i in range(3):
                point[i] = low_passed[i] + w * (point[i] - low_passed[i])
    if f[HAND_TAU] > 0:
        low_passed[:] = point  # NaN when the hand is lost: the low-pass restarts
    first = seen and math.isnan(prev[0])
    old[:] = prev
    sx, sy, sz = point[0] - prev[0], point[1] - prev[1], point[2] - prev[2]
    moved = seen and not first and math.sqrt(sx * sx + sy * sy + sz * sz) > f[MIN_STEP]
    if first or moved:
        prev[:] = point
    return seen, dt, moved


@njit(cache=True)
def _follow_trail(tk, point, seen, f, trail_t, trail_p, trail):
    """The hand's samples of the last dir_window seconds [start, end) (GoalEstimator._trail): the newest
    appended, the oldest kept the latest at least dir_window old; emptied by a tracking loss."""
    if not seen:
        trail[0] = trail[1]
        return
    trail_t[trail[1]] = tk
    trail_p[trail[1]] = point
    trail[1] += 1
    while trail[1] - trail[0] > 1 and tk - trail_t[trail[0] + 1] >= f[DIR_WINDOW]:
        trail[0] += 1


@njit(cache=True)
def _hand_speed(tk, point, seen, recent_t, recent_p, recent):
    """The hand's speed from the earliest of its samples of the last SPEED_BASELINE_S, 0 at the first
    after a loss (GoalEstimator._hand_speed, for dwell_speed); [start, end) of the samples kept."""
    if not seen:
        recent[0] = recent[1]
        return 0.0
    recent_t[recent[1]] = tk
    recent_p[recent[1]] = point
    recent[1] += 1
    while recent[1] - recent[0] > 2 and tk - recent_t[recent[0] + 1] >= SPEED_BASELINE_S:
        recent[0] += 1
    t0, p0 = recent_t[recent[0]], recent_p[recent[0]]
    if tk <= t0:
        return 0.0
    dx, dy, dz = point[0] - p0[0], point[1] - p0[1], point[2] - p0[2]
    return math.sqrt(dx * dx + dy * dy + dz * dz) / (tk - t0)


@njit(cache=True)
def _at_goal(goals, point, seen, moved, dt, speed, f, flags, extra):
    """The at-goal evidence into ``extra`` (kappa_near for a move, the dwell for a still hand slower than
    dwell_speed); whether a still hand dwells (and so updates)."""
    extra[:] = 0.0
    if not (flags[LIKELIHOOD] and (f[KAPPA_NEAR] > 0 or f[DWELL] > 0) and seen):
        return False
    near, zone = nearest(goals, point, f)
    if zone and moved and f[KAPPA_NEAR] > 0:
        extra[near] = f[KAPPA_NEAR]
    if zone and not moved and f[DWELL] > 0 and f[DWELL] * dt > 0.0 and speed < f[DWELL_SPEED]:
        extra[near] = f[DWELL] * dt
        return True
    return False


@njit(cache=True)
def _push(v, window, counters, flags, means):
    """φ of the new vector v over the window, which moves on (GoalEstimator._push)."""
    g, m_len = v.shape[0], flags[M]
    seen_n = min(counters[COUNTS] + 1, m_len)
    for j in range(g):
        total = 0.0
        for i in range(window.shape[0] if m_len > 1 else 0):
            total += window[i, j]
        means[j] = (total + v[j]) / seen_n
    if m_len > 1:
        window[counters[WHEAD]] = v
        counters[WHEAD] = (counters[WHEAD] + 1) % (m_len - 1)
        counters[COUNTS] = min(counters[COUNTS] + 1, m_len - 1)
    return means.max() if not flags[PHI_MEAN] else means.sum() / g


@njit(cache=True)
def _emission(moved, use_gaze, s, m, v, extra, kg, f, flags, window, counters, scratch, b):
    """The update's emission into ``b``: v from the motion, the gaze or the dwell, φ, then the paper's or
    the likelihood emission. Returns φ."""
    g = m.shape[0]
    means, work = scratch[:g], scratch[g:]
    if flags[LIKELIHOOD]:
        if not (moved or use_gaze):
            s[:] = 1.0
        for j in range(g):
            v[j] = m[j] * s[j] if moved else (s[j] if use_gaze else (1.0 if extra[j] > 0.0 else 0.0))
        phi = _push(v, window, counters, flags, means)
        likelihood_emission(m, s, phi, kg, extra, f, b, work)
    else:
        for j in range(g):
            v[j] = m[j] * s[j]
        phi = _push(v, window, counters, flags, means)
        paper_emission(v, phi, f[PHI_THRESHOLD], b)
    return phi


@njit(cache=True)
def _fold(tk, b, f, flags, belief, log_delta, counters, clock, new, last_p):
    """Fold b into the decoder over the time since the last update; on success the probabilities into
    ``last_p``. Returns whether it updated."""
    g = belief.shape[0] - 2
    tdt = f[TRANSITION_DT]
    k = 1.0
    if tdt > 0:  # the update's time step in transition intervals, to 6 decimals
        dt = tdt if math.isnan(clock[T_UPDATE]) else min(max(tk - clock[T_UPDATE], 0.0), _MAX_DT)
        k = np.round(dt / tdt, 6)
    tm = terms(k, g, f, flags)
    started = counters[STARTED] == 1 or flags[FIRST_TRANSITION] == 1
    ok = viterbi(log_delta, b, started, tm, new) if flags[VITERBI] else forward(belief, b, started, tm, new)
    if not ok:
        return False
    counters[STARTED] = 1
    clock[T_UPDATE] = tk
    if flags[VITERBI]:
        total = 0.0
        for j in range(g + 2):
            last_p[j] = math.exp(log_delta[j])
            total += last_p[j]
        for j in range(g + 2):
            last_p[j] /= total
    else:
        last_p[:] = belief
    return True


@njit(cache=True)
def run_trace(t, hand, head, gaze, goals, f, flags):
    """The per-sample estimates of one trace: probabilities (n, g + 2), state indices (n,), updated (n,),
    and the validation v (n, g; NaN before the first update) and φ (n,) of the latest update's emission.

    ``t`` (n,), ``hand``, ``head``, ``gaze`` (n, 3; NaN rows where missing), ``goals`` (g, 3), ``f`` and
    ``flags`` the parameters in the order of :data:`FLOATS` and :data:`INTS`."""
    n, g = t.shape[0], goals.shape[0]
    P, S, U = np.zeros((n, g + 2)), np.zeros(n, np.int64), np.zeros(n, np.bool_)
    V, PHI, phi = np.zeros((n, g)), np.zeros(n), 0.0  # v and φ of the latest emission stand until the next
    belief, log_delta = np.zeros(g + 2), np.full(g + 2, -math.inf)
    belief[g] = 1.0
    log_delta[g] = 0.0
    clock, counters = np.full(3, math.nan), np.zeros(3, np.int64)
    window = np.zeros((max(flags[M] - 1, 1), g))
    prev, low_passed, point, old = np.full(3, math.nan), np.full(3, math.nan), np.empty(3), np.empty(3)
    gaze_state = (np.full(n + 1, math.inf), np.zeros((n + 1, 3)), np.zeros(2, np.int64), np.full(3, math.nan),
                  goals, np.zeros(g))  # the gaze window's times, unit gazes, [start, end), the head, goals, scratch
    recent = np.full(max(flags[SMOOTH], 1), -1, np.int64)
    trail_t, trail_p, trail = np.zeros(n), np.zeros((n, 3)), np.zeros(2, np.int64)  # the hand's recent samples
    speed_t, speed_p, speed_kept = np.zeros(n), np.zeros((n, 3)), np.zeros(2, np.int64)  # the same, for its speed
    s, m, v, extra = np.ones(g), np.ones(g), np.full(g, math.nan), np.zeros(g)
    origin, origin_s = np.full(3, math.nan), np.zeros(g)  # where the reach started, its snapshot
    b, new, scratch = np.zeros(g + 2), np.zeros(g + 2), np.zeros(2 * g + 2)
    last_p = belief.copy()
    last_s = state(last_p, log_delta, True, f, flags, gaze_state)
    for k in range(n):
        has_gaze, kg = _gaze_step(t[k], head[k], gaze[k], goals, f, flags, s, clock, gaze_state)
        seen, dt, moved = _hand_step(t[k], hand[k], f, clock, prev, low_passed, point, old)
        if f[KAPPA_DIR] > 0 or f[KAPPA_ORIGIN] > 0:
            _follow_trail(t[k], point, seen, f, trail_t, trail_p, trail)
        speed = 0.0 if math.isinf(f[DWELL_SPEED]) else _hand_speed(t[k], point, seen, speed_t, speed_p, speed_kept)
        dwelt = _at_goal(goals, point, seen, moved, dt, speed, f, flags, extra)
        if moved and flags[LIKELIHOOD] and f[KAPPA_DIR] > 0:
            direction(goals, trail_p, trail, point, f, flags, extra)
        if seen and flags[LIKELIHOOD] and f[KAPPA_ORIGIN] > 0:
            origin_evidence(goals, trail_t, trail_p, trail, t[k], point, moved, has_gaze, f, flags, origin, origin_s, extra)
        use_gaze = flags[LIKELIHOOD] and not moved and flags[GAZE_UPDATES] and has_gaze
        ok = False
        if moved or use_gaze or dwelt:
            m[:] = 1.0
            if moved:
                motion_validation(goals, old, point, flags[SPHERE], m)
            phi = _emission(moved, use_gaze, s, m, v, extra, kg, f, flags, window, counters, scratch, b)
            ok = _fold(t[k], b, f, flags, belief, log_delta, counters, clock, new, last_p)
            if ok:
                last_s = state(last_p, log_delta, has_gaze, f, flags, gaze_state)
        P[k] = last_p
        V[k] = v
        PHI[k] = phi
        U[k] = ok
        S[k] = mode_state(recent, last_s) if flags[SMOOTH] else last_s
    return P, S, U, V, PHI


def parameters(p, g: int) -> tuple[np.ndarray, np.ndarray]:
    """The ``f`` and ``flags`` arrays of :func:`run_trace` for an EstimatorParams ``p`` and g goals."""
    tr = p.transition
    values = {name: getattr(p, name, None) for name in FLOATS}
    values.update(alpha=tr.alpha, delta=tr.delta, gamma=tr.gamma, beta_each=tr.beta_each(g))
    f = np.array([math.nan if values[name] is None else float(values[name]) for name in FLOATS])
    derived = {"sphere": p.validation == "sphere", "viterbi": p.decoder == "viterbi",
               "likelihood": p.emission == "likelihood", "phi_mean": p.phi_mode == "mean",
               "fixation_gate": p.fixation_gate}
    flags = np.array([derived[name] if name in derived else getattr(p, name) for name in INTS], np.int64)
    return f, flags
