"""The batch estimator's compiled recursion: one trace, sample by sample, as ``GoalEstimator.update`` runs
it, in numba (:mod:`hair.estimation.batch` calls it once per trace).

Each piece mirrors the per-sample path's (its name in brackets): the gaze input and the gaze read as none
when it points off every goal [``_gaze_input``, ``_off_goals``], the hand's low-pass and the update
selection [``_hand_step``], the at-goal evidence [``_near_evidence``], the motion and gaze validation
[:mod:`~hair.estimation.validation`], the φ window [``_push``], the two emissions
[:mod:`~hair.estimation.emission`], the transition over each update's time step and the forward filter or
Viterbi [:mod:`~hair.estimation.hmm`], the reported state with the commitment thresholds and the gaze
gates [``_state_index``, :class:`~hair.estimation.fixation.GazeMotion`], the smoothing [``_smooth``]. The
parameters come in as two arrays (``FLOATS``, ``INTS``: their order), None as NaN.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["FLOATS", "INTS", "parameters", "run_trace"]

FLOATS = ("kappa", "kappa_gaze", "unknown_margin", "unknown_floor", "gaze_cone", "phi_threshold", "near_m",
          "near_ratio", "kappa_near", "dwell", "hand_tau", "min_step", "gaze_dt", "gaze_off_goals",
          "transition_dt", "commit", "commit_no_gaze", "commit_fixation", "commit_heading", "fixation_window",
          "fixation_speed", "fixation_lead", "alpha", "delta", "gamma", "beta_each")
"""The float parameters in the order :func:`run_trace` reads them (None as NaN; beta_each for the trace's
goal count)."""
INTS = ("sphere", "viterbi", "likelihood", "phi_mean", "m", "smooth", "gaze_updates", "fixation_gate",
        "transposed")
"""The integer and flag parameters in the order :func:`run_trace` reads them."""

_MAX_DT = 0.1  # as the estimator: dwell, gaze and transition intervals are capped at this [s]
_NEUTRAL = 0.5  # validation.NEUTRAL
_STEP = 2.0 * math.pi / 32  # validation.CIRCLE_POINTS
_TANH_01 = math.tanh(0.1)
(KAPPA, KAPPA_GAZE, UNKNOWN_MARGIN, UNKNOWN_FLOOR, GAZE_CONE, PHI_THRESHOLD, NEAR_M, NEAR_RATIO, KAPPA_NEAR, DWELL,
 HAND_TAU, MIN_STEP, GAZE_DT, GAZE_OFF_GOALS, TRANSITION_DT, COMMIT, COMMIT_NO_GAZE, COMMIT_FIXATION, COMMIT_HEADING,
 FIXATION_WINDOW, FIXATION_SPEED, FIXATION_LEAD, ALPHA, DELTA, GAMMA, BETA_EACH) = range(len(FLOATS))
SPHERE, VITERBI, LIKELIHOOD, PHI_MEAN, M, SMOOTH, GAZE_UPDATES, FIXATION_GATE, TRANSPOSED = range(len(INTS))


@njit(cache=True)
def _gaze_validation(goals, head, gaze, out):
    """s per goal: the cosine between the gaze and the direction to the goal, at least 0; 1 for a goal at
    the head or where undefined."""
    for j in range(goals.shape[0]):
        tx, ty, tz = goals[j, 0] - head[0], goals[j, 1] - head[1], goals[j, 2] - head[2]
        dist = math.sqrt(tx * tx + ty * ty + tz * tz)
        cos = (tx * gaze[0] + ty * gaze[1] + tz * gaze[2]) / dist if dist > 0.0 else math.nan
        s = max(cos, 0.0) if not math.isnan(cos) else math.nan
        out[j] = 1.0 if (math.isnan(s) or dist <= 1e-12) else s


@njit(cache=True)
def _motion_validation(goals, prev, cur, sphere, out):
    """m per goal: how well the step prev -> cur heads for it (the circle or sphere validation)."""
    sx, sy, sz = cur[0] - prev[0], cur[1] - prev[1], cur[2] - prev[2]
    rad = math.sqrt(sx * sx + sy * sy + sz * sz)
    for j in range(goals.shape[0]):
        dx, dy, dz = cur[0] - goals[j, 0], cur[1] - goals[j, 1], cur[2] - goals[j, 2]
        d = math.sqrt(dx * dx + dy * dy + dz * dz)
        rx, ry, rz = prev[0] - goals[j, 0], prev[1] - goals[j, 1], prev[2] - goals[j, 2]
        if sphere:
            d_prev = math.sqrt(rx * rx + ry * ry + rz * rz)
            d_max, d_min = d_prev + rad, abs(d_prev - rad)
        else:
            base = (rx * rx + ry * ry + rz * rz) + rad * rad
            rho, phi = math.hypot(rx, ry), math.atan2(ry, rx)
            hi = rho * math.cos(np.rint(phi / _STEP) * _STEP - phi)
            lo = rho * math.cos(np.rint((phi + math.pi) / _STEP) * _STEP - phi)
            d_max = math.sqrt(max(base + 2.0 * rad * hi, 0.0))
            d_min = math.sqrt(max(base + 2.0 * rad * lo, 0.0))
        span = d_max - d_min
        out[j] = _NEUTRAL if span <= 1e-12 else min(max((d_max - d) / span, 0.0), 1.0)


@njit(cache=True)
def _top_two(x):
    """The largest entry, its index and the second largest (-inf for one entry)."""
    k, second = 0, -math.inf
    for j in range(1, x.shape[0]):
        if x[j] > x[k]:
            second, k = x[k], j
        elif x[j] > second:
            second = x[j]
    return x[k], k, second


@njit(cache=True)
def _paper_emission(v, phi, threshold, b):
    g = v.shape[0]
    if phi > threshold:
        top, _, second = _top_two(v)
        delta = top - second if g >= 2 else v[0]
        for j in range(g):
            b[j] = math.tanh(v[j])
        b[g], b[g + 1] = math.tanh(1.0 - delta), 0.0
    else:
        b[:g] = 0.0
        b[g], b[g + 1] = _TANH_01, math.tanh(1.0 - phi)
    b /= b.sum()


@njit(cache=True)
def _likelihood_emission(m, s, phi, kg, extra, f, b, work):
    """The ``likelihood`` emission (emission.likelihood_emission_one), the paper's under φ's threshold."""
    g = m.shape[0]
    if not phi > f[PHI_THRESHOLD]:
        for j in range(g):
            work[j] = m[j] * s[j]
        _paper_emission(work[:g], phi, f[PHI_THRESHOLD], b)
        return
    goal = work[:g]
    for j in range(g):
        goal[j] = f[KAPPA] * (m[j] - 1.0) + kg * (s[j] - 1.0) + extra[j]
    top, _, second = _top_two(goal)
    gap = top - second if g > 1 else f[UNKNOWN_MARGIN]
    unknown = max(top - min(gap, f[UNKNOWN_MARGIN]), -f[UNKNOWN_FLOOR])
    if f[GAZE_CONE] > 0 and (s != 1.0).any():
        unknown = max(unknown, f[KAPPA] * (m.max() - 1.0) + kg * (math.cos(f[GAZE_CONE]) - 1.0))
    ref = max(top, unknown)
    for j in range(g):
        b[j] = math.exp(goal[j] - ref)
    b[g], b[g + 1] = math.exp(unknown - ref), 0.0
    b /= b.sum()


@njit(cache=True)
def _terms(k, g, f, flags):
    """(stay, g2u, u2g, u2x, u2u, x2u, x2x) over a time step of k transition intervals (hmm._Terms)."""
    alpha, delta, u2g, u2x = f[ALPHA], f[DELTA], f[BETA_EACH], f[GAMMA]
    if k != 1.0:
        alpha = 1.0 - (1.0 - f[ALPHA]) ** k
        delta = 1.0 - (1.0 - f[DELTA]) ** k
        out = g * u2g + f[GAMMA]
        scale = (1.0 - (1.0 - min(out, 1.0)) ** k) / out if out > 0.0 else 1.0
        u2g, u2x = u2g * scale, u2x * scale
    stay, g2u, u2u, x2u, x2x = 1.0 - alpha, alpha, max(0.0, 1.0 - g * u2g - u2x), delta, 1.0 - delta
    if flags[TRANSPOSED]:
        g2u, u2g, u2x, x2u = u2g, g2u, x2u, u2x
    return stay, g2u, u2g, u2x, u2u, x2u, x2x


@njit(cache=True)
def _forward(belief, b, started, tm):
    """One forward step; False (and nothing changed) if the emission zeroes every state."""
    stay, g2u, u2g, u2x, u2u, x2u, x2x = tm
    g = belief.shape[0] - 2
    new = np.empty_like(belief)
    if started:
        goals = belief[:g].sum()
        for j in range(g):
            new[j] = belief[j] * stay + belief[g] * u2g
        new[g] = g2u * goals + belief[g] * u2u + belief[g + 1] * x2u
        new[g + 1] = belief[g] * u2x + belief[g + 1] * x2x
    else:
        new[:] = belief
    new *= b
    total = new.sum()
    if not total > 0.0:
        return False
    belief[:] = new / total
    return True


@njit(cache=True)
def _log(x):
    return math.log(x) if x > 0.0 else -math.inf


@njit(cache=True)
def _viterbi(log_delta, b, started, tm):
    """One Viterbi step in log space (the lockstep's tie rules); False if every state is impossible."""
    stay, g2u, u2g, u2x, u2u, x2u, x2x = (_log(tm[0]), _log(tm[1]), _log(tm[2]), _log(tm[3]), _log(tm[4]),
                                          _log(tm[5]), _log(tm[6]))
    g = log_delta.shape[0] - 2
    new = np.empty_like(log_delta)
    if started:
        u, x = log_delta[g], log_delta[g + 1]
        best = log_delta[:g].max() if g else -math.inf
        for j in range(g):
            a, c = log_delta[j] + stay, u + u2g
            new[j] = a if a >= c else c
        c_goal, c_u, c_x = best + g2u, u + u2u, x + x2u
        new[g] = c_goal if (c_goal >= c_u and c_goal >= c_x) else (c_u if c_u >= c_x else c_x)
        new[g + 1] = max(u + u2x, x + x2x)
    else:
        new[:] = log_delta
    for j in range(g + 2):
        new[j] += _log(b[j])
    top = new.max()
    if not top > -math.inf:
        return False
    log_delta[:] = new - top
    return True


@njit(cache=True)
def _follow_gaze(gt, gv, window, t, gaze, f):
    """Push the sample's unit gaze into the gaze window [start, end) of the last fixation_window seconds."""
    cut = t - f[FIXATION_WINDOW] - 1e-9
    while window[0] < window[1] and gt[window[0]] <= cut:
        window[0] += 1
    n = math.sqrt(gaze[0] * gaze[0] + gaze[1] * gaze[1] + gaze[2] * gaze[2])
    gt[window[1]] = t
    gv[window[1]] = gaze / n
    window[1] += 1


@njit(cache=True)
def _gaze_gates(gt, gv, window, head, goals, f, s):
    """(resting, heading): whether the gaze turns slower than fixation_speed, and the goal it heads for
    (-1: none), from the least-squares slope of the unit gaze over the window (GazeMotion)."""
    a, e = window[0], window[1]
    n = e - a
    last = max(e - 1, 0)
    st = stt = 0.0
    sv, sdv = np.zeros(3), np.zeros(3)
    for i in range(a, e):
        d = gt[i] - gt[last]
        st += d
        stt += d * d
        sv += gv[i]
        sdv += d * gv[i]
    mean = st / max(n, 1)
    var = stt - mean * st
    good = n >= 2 and var > 0.0
    vel = (sdv - mean * sv) / (var if good else 1.0)
    resting = good and math.sqrt((vel * vel).sum()) <= f[FIXATION_SPEED]
    ahead = gv[last] + f[FIXATION_LEAD] * vel
    norm = math.sqrt((ahead * ahead).sum())
    if not (good and norm > 1e-12 and not math.isnan(head[0])):
        return resting, -1
    _gaze_validation(goals, head, ahead / norm, s)
    top, k, _ = _top_two(s)
    return resting, k if top > 0.0 else -1


@njit(cache=True)
def _state(probs, log_delta, has_gaze, f, flags, gaze_state):
    """The reported state index (GoalEstimator._state_index; g: unknown, g + 1: irrational)."""
    g = probs.shape[0] - 2
    map_index = int(np.argmax(log_delta if flags[VITERBI] else probs))
    commit = f[COMMIT] if (has_gaze or math.isnan(f[COMMIT_NO_GAZE])) else f[COMMIT_NO_GAZE]
    if math.isnan(commit):
        return map_index
    top, k, _ = _top_two(probs[:g])
    if top >= commit:
        return k
    if flags[FIXATION_GATE] and has_gaze:
        fix, heading = f[COMMIT_FIXATION], f[COMMIT_HEADING]
        low = min(fix if not math.isnan(fix) else math.inf, heading if not math.isnan(heading) else math.inf)
        if top >= low:
            gt, gv, window, head, goals, s = gaze_state
            resting, toward = _gaze_gates(gt, gv, window, head, goals, f, s)
            if (not math.isnan(fix) and top >= fix and resting) or (not math.isnan(heading) and top >= heading
                                                                     and toward == k):
                return k
    return g if probs[g] >= probs[g + 1] else g + 1


@njit(cache=True)
def _smoothed(recent, state):
    """The most frequent of the last ``smooth`` states, ties to the latest (GoalEstimator._smooth)."""
    recent[:-1] = recent[1:]
    recent[-1] = state
    best, best_key = state, -1
    for i in range(recent.shape[0]):
        label = recent[i]
        if label < 0:
            continue
        count, latest = 0, 0
        for j in range(recent.shape[0]):
            if recent[j] == label:
                count += 1
                latest = j
        key = count * (recent.shape[0] + 1) + latest
        if key > best_key:
            best, best_key = label, key
    return best


@njit(cache=True)
def _nearest(goals, point, f):
    """The goal nearest the point and whether the point is in its at-goal zone."""
    g = goals.shape[0]
    d = np.empty(g)
    for j in range(g):
        dx, dy, dz = point[0] - goals[j, 0], point[1] - goals[j, 1], point[2] - goals[j, 2]
        d[j] = math.sqrt(dx * dx + dy * dy + dz * dz)
    first, k, second = _top_two(-d)
    first, second = -first, -second
    return k, first < f[NEAR_M] and first <= f[NEAR_RATIO] * second


@njit(cache=True)
def _transition_scale(t, t_update, f):
    """The update's time step in transition intervals (1 without transition_dt), to 6 decimals."""
    if f[TRANSITION_DT] <= 0:
        return 1.0
    tdt = f[TRANSITION_DT] if math.isnan(t_update) else min(max(t - t_update, 0.0), _MAX_DT)
    return np.round(tdt / f[TRANSITION_DT], 6)


@njit(cache=True)
def run_trace(t, hand, head, gaze, goals, f, flags):
    """The per-sample estimates of one trace: probabilities (n, g + 2), state indices (n,), updated (n,).

    ``t`` (n,), ``hand``, ``head``, ``gaze`` (n, 3; NaN rows where missing), ``goals`` (g, 3), ``f`` and
    ``flags`` the parameters in the order of :data:`FLOATS` and :data:`INTS`."""
    n, g = t.shape[0], goals.shape[0]
    P, S, U = np.zeros((n, g + 2)), np.zeros(n, np.int64), np.zeros(n, np.bool_)
    belief = np.zeros(g + 2)
    belief[g] = 1.0
    log_delta = np.full(g + 2, -math.inf)
    log_delta[g] = 0.0
    started = False
    m_len = flags[M]
    window, whead, counts = np.zeros((max(m_len - 1, 1), g)), 0, 0
    prev, smoothed = np.full(3, math.nan), np.full(3, math.nan)
    t_hand = t_obs = t_update = math.nan
    gt, gv, gwin = np.full(n + 1, math.inf), np.zeros((n + 1, 3)), np.zeros(2, np.int64)
    head_seen = np.full(3, math.nan)
    recent = np.full(max(flags[SMOOTH], 1), -1, np.int64)
    s, m, v, extra = np.ones(g), np.ones(g), np.zeros(g), np.zeros(g)
    b, work, scratch = np.zeros(g + 2), np.zeros(g + 2), np.zeros(g)
    gaze_state = (gt, gv, gwin, head_seen, goals, scratch)
    last_p = belief.copy()
    last_s = _state(last_p, log_delta, True, f, flags, gaze_state)
    for k in range(n):
        tk = t[k]
        # the gaze: its validation, read as none when it points off every goal, its weight, its window
        has_gaze = not math.isnan(gaze[k, 0])
        s[:] = 1.0
        if has_gaze:
            _gaze_validation(goals, head[k], gaze[k], s)
            best = s.max()
            if f[GAZE_OFF_GOALS] > 0 and 0.0 < best < math.cos(f[GAZE_OFF_GOALS]):
                has_gaze = False
                s[:] = 1.0
        gdt = f[GAZE_DT] if math.isnan(t_obs) else min(max(tk - t_obs, 0.0), _MAX_DT)
        t_obs = tk
        kg = f[KAPPA_GAZE] * gdt / f[GAZE_DT] if f[GAZE_DT] > 0 else f[KAPPA_GAZE]
        if flags[FIXATION_GATE] and has_gaze:
            _follow_gaze(gt, gv, gwin, tk, gaze[k], f)
            head_seen[:] = head[k]
        # the hand: its low-pass, and whether it moved beyond min_step since the last update
        seen = not math.isnan(hand[k, 0])
        dt = min(max(tk - t_hand, 0.0), _MAX_DT) if (seen and not math.isnan(t_hand)) else 0.0
        point = hand[k].copy()
        if seen:
            t_hand = tk
            if f[HAND_TAU] > 0 and not math.isnan(smoothed[0]):
                point = smoothed + (1.0 - math.exp(-dt / f[HAND_TAU])) * (point - smoothed)
        if f[HAND_TAU] > 0:
            smoothed[:] = point if seen else np.full(3, math.nan)
        first = seen and math.isnan(prev[0])
        old = prev.copy()
        sx, sy, sz = point[0] - prev[0], point[1] - prev[1], point[2] - prev[2]
        moved = seen and not first and math.sqrt(sx * sx + sy * sy + sz * sz) > f[MIN_STEP]
        if first or moved:
            prev[:] = point
        # the at-goal evidence, and whether a still hand updates (from the gaze or the dwell)
        extra[:] = 0.0
        use_gaze = dwelt = False
        if flags[LIKELIHOOD] and (f[KAPPA_NEAR] > 0 or f[DWELL] > 0) and seen:
            near, zone = _nearest(goals, point, f)
            if zone and moved and f[KAPPA_NEAR] > 0:
                extra[near] = f[KAPPA_NEAR]
            if zone and not moved and f[DWELL] > 0 and f[DWELL] * dt > 0.0:
                extra[near] = f[DWELL] * dt
                dwelt = True
        if flags[LIKELIHOOD]:
            use_gaze = (not moved) and flags[GAZE_UPDATES] and has_gaze
        ok = False
        if moved or use_gaze or dwelt:
            m[:] = 1.0
            if moved:
                _motion_validation(goals, old, point, flags[SPHERE], m)
            if flags[LIKELIHOOD]:
                if not (moved or use_gaze):
                    s[:] = 1.0
                for j in range(g):
                    v[j] = m[j] * s[j] if moved else (s[j] if use_gaze else (1.0 if extra[j] > 0.0 else 0.0))
            else:
                v[:] = m * s
            # the φ window (GoalEstimator._push)
            means = window.sum(axis=0) + v if m_len > 1 else v.copy()
            means /= min(counts + 1, m_len)
            phi = means.max() if not flags[PHI_MEAN] else means.sum() / g
            if m_len > 1:
                window[whead] = v
                whead = (whead + 1) % (m_len - 1)
                counts = min(counts + 1, m_len - 1)
            if flags[LIKELIHOOD]:
                _likelihood_emission(m, s, phi, kg, extra, f, b, work)
            else:
                _paper_emission(v, phi, f[PHI_THRESHOLD], b)
            tm = _terms(_transition_scale(tk, t_update, f), g, f, flags)
            ok = _viterbi(log_delta, b, started, tm) if flags[VITERBI] else _forward(belief, b, started, tm)
            if ok:
                started = True
                t_update = tk
                if flags[VITERBI]:
                    e = np.exp(log_delta)
                    last_p = e / e.sum()
                else:
                    last_p = belief.copy()
                last_s = _state(last_p, log_delta, has_gaze, f, flags, gaze_state)
        P[k] = last_p
        U[k] = ok
        S[k] = _smoothed(recent, last_s) if flags[SMOOTH] else last_s
    return P, S, U


def parameters(p, g: int) -> tuple[np.ndarray, np.ndarray]:
    """The ``f`` and ``flags`` arrays of :func:`run_trace` for an EstimatorParams ``p`` and g goals."""
    tr = p.transition
    values = {name: getattr(p, name, None) for name in FLOATS}
    values.update(alpha=tr.alpha, delta=tr.delta, gamma=tr.gamma, beta_each=tr.beta_each(g))
    f = np.array([math.nan if values[name] is None else float(values[name]) for name in FLOATS])
    flags = np.array([p.validation == "sphere", p.decoder == "viterbi", p.emission == "likelihood",
                      p.phi_mode == "mean", p.m, p.smooth, p.gaze_updates, p.fixation_gate, tr.transposed], np.int64)
    return f, flags
