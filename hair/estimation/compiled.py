"""The estimator's pieces in compiled form (numba), for :mod:`hair.estimation.batch_kernel`: the motion
and gaze validation, the two emissions, the transition over a time step, the forward filter and Viterbi,
the gaze window and its gates, the reported state, the smoothing. Each mirrors the per-sample path's
(:mod:`~hair.estimation.validation`, :mod:`~hair.estimation.emission`, :mod:`~hair.estimation.hmm`,
:mod:`~hair.estimation.fixation`, ``GoalEstimator._state_index`` and ``_smooth``), on one trace's arrays.
Parameters are read from the two arrays :data:`FLOATS` and :data:`INTS` name (None as NaN), derived
from EstimatorParams' fields.
"""

from __future__ import annotations

import fcntl
import hashlib
import math
from pathlib import Path

import numpy as np
from numba import njit

from hair.estimation.params import flag_fields, float_fields
from hair.estimation.validation import CIRCLE_POINTS, NEUTRAL

FLOATS = (*float_fields(), "beta_each")
"""The float parameters in the order the kernels read them: every float field of EstimatorParams (None as
NaN), then beta_each for the trace's goal count. Derived from the fields: a new one needs no edit here."""
INTS = (*flag_fields(), "sphere", "viterbi", "likelihood", "phi_mean", "fixation_gate")
"""The integer and flag parameters in the order the kernels read them: every int and bool field, then the
choices the kernels branch on."""



def _drop_stale_caches() -> None:
    """numba's cache of a kernel is keyed by its own file's time stamp, and it freezes the globals it read,
    such as the parameter indices below: a parameter added to EstimatorParams moves them without touching
    this file. So the cached kernels of this module and of batch_kernel are dropped whenever the layout
    of FLOATS and INTS differs from the one they were compiled with (a stamp beside the caches). The check
    holds a lock on the stamp, so processes importing at once (``pytest -n 2``, a sweep's workers) drop
    the caches at most once and never one another's fresh ones."""
    cache = Path(__file__).with_name("__pycache__")
    layout = hashlib.sha256(repr((FLOATS, INTS)).encode()).hexdigest()
    stamp = cache / "kernel_layout.txt"
    try:
        cache.mkdir(exist_ok=True)
        with open(cache / "kernel_layout.lock", "a") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)
            if stamp.exists() and stamp.read_text() == layout:
                return
            for old in (*cache.glob("compiled.*.nb[ic]"), *cache.glob("batch_kernel.*.nb[ic]")):
                old.unlink(missing_ok=True)
            stamp.write_text(layout)
    except OSError:  # a read-only install: numba then keeps no cache there either
        pass


_drop_stale_caches()
_STEP = 2.0 * math.pi / CIRCLE_POINTS
_TANH_01 = math.tanh(0.1)
# Where the kernels find each parameter they read (by name, so the lists above may grow in any order).
(KAPPA, KAPPA_GAZE, UNKNOWN_MARGIN, UNKNOWN_FLOOR, GAZE_CONE, PHI_THRESHOLD, NEAR_M, NEAR_RATIO, KAPPA_NEAR, DWELL,
 HAND_TAU, MIN_STEP, GAZE_DT, GAZE_OFF_GOALS, TRANSITION_DT, COMMIT, COMMIT_NO_GAZE, COMMIT_FIXATION, COMMIT_HEADING,
 FIXATION_WINDOW, FIXATION_SPEED, FIXATION_LEAD, ALPHA, DELTA, GAMMA, BETA_EACH, KAPPA_DIR, DIR_WINDOW,
 DIR_MIN_M, KAPPA_ORIGIN, ORIGIN_SPEED, ORIGIN_MIN_M, ORIGIN_CAP, DWELL_SPEED) = map(FLOATS.index, (
    "kappa", "kappa_gaze", "unknown_margin", "unknown_floor", "gaze_cone", "phi_threshold", "near_m", "near_ratio",
    "kappa_near", "dwell", "hand_tau", "min_step", "gaze_dt", "gaze_off_goals", "transition_dt", "commit",
    "commit_no_gaze", "commit_fixation", "commit_heading", "fixation_window", "fixation_speed", "fixation_lead",
    "alpha", "delta", "gamma", "beta_each", "kappa_dir", "dir_window", "dir_min_m", "kappa_origin", "origin_speed", "origin_min_m", "origin_cap",
    "dwell_speed"))
(SPHERE, VITERBI, LIKELIHOOD, PHI_MEAN, M, SMOOTH, GAZE_UPDATES, FIXATION_GATE, TRANSPOSED, DIR_PLANAR,
 ORIGIN_WITH_GAZE, FIRST_TRANSITION) = map(INTS.index, (
    "sphere", "viterbi", "likelihood", "phi_mean", "m", "smooth", "gaze_updates", "fixation_gate", "transpose_T",
    "dir_planar", "origin_with_gaze", "first_transition"))


@njit(cache=True)
def gaze_validation(goals, head, gaze, out):
    """s per goal: the cosine between the gaze and the direction to the goal, at least 0; 1 for a goal at
    the head or where undefined."""
    for j in range(goals.shape[0]):
        tx, ty, tz = goals[j, 0] - head[0], goals[j, 1] - head[1], goals[j, 2] - head[2]
        dist = math.sqrt(tx * tx + ty * ty + tz * tz)
        cos = (tx * gaze[0] + ty * gaze[1] + tz * gaze[2]) / dist if dist > 0.0 else math.nan
        s = max(cos, 0.0) if not math.isnan(cos) else math.nan
        out[j] = 1.0 if (math.isnan(s) or dist <= 1e-12) else s


@njit(cache=True)
def motion_validation(goals, prev, cur, sphere, out):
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
        out[j] = NEUTRAL if span <= 1e-12 else min(max((d_max - d) / span, 0.0), 1.0)


@njit(cache=True)
def top_two(x):
    """The largest entry, its index and the second largest (-inf for one entry)."""
    k, second = 0, -math.inf
    for j in range(1, x.shape[0]):
        if x[j] > x[k]:
            second, k = x[k], j
        elif x[j] > second:
            second = x[j]
    return x[k], k, second


@njit(cache=True)
def paper_emission(v, phi, threshold, b):
    g = v.shape[0]
    if phi > threshold:
        top, _, second = top_two(v)
        delta = top - second if g >= 2 else v[0]
        for j in range(g):
            b[j] = math.tanh(v[j])
        b[g], b[g + 1] = math.tanh(1.0 - delta), 0.0
    else:
        b[:g] = 0.0
        b[g], b[g + 1] = _TANH_01, math.tanh(1.0 - phi)
    b /= b.sum()


@njit(cache=True)
def likelihood_emission(m, s, phi, kg, extra, f, b, work):
    """The ``likelihood`` emission (emission.likelihood_emission_one), the paper's under φ's threshold."""
    g = m.shape[0]
    if not phi > f[PHI_THRESHOLD]:
        for j in range(g):
            work[j] = m[j] * s[j]
        paper_emission(work[:g], phi, f[PHI_THRESHOLD], b)
        return
    goal = work[:g]
    for j in range(g):
        goal[j] = f[KAPPA] * (m[j] - 1.0) + kg * (s[j] - 1.0) + extra[j]
    top, _, second = top_two(goal)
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
def terms(k, g, f, flags):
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
def forward(belief, b, started, tm, new):
    """One forward step; False (and nothing changed) if the emission zeroes every state. ``new``: scratch."""
    stay, g2u, u2g, u2x, u2u, x2u, x2x = tm
    g = belief.shape[0] - 2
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
    for j in range(g + 2):
        belief[j] = new[j] / total
    return True


@njit(cache=True)
def log(x):
    return math.log(x) if x > 0.0 else -math.inf


@njit(cache=True)
def viterbi(log_delta, b, started, tm, new):
    """One Viterbi step in log space (the numpy forms' tie rules); False if every state is impossible.
    ``new``: scratch."""
    stay, g2u, u2g, u2x, u2u, x2u, x2x = (log(tm[0]), log(tm[1]), log(tm[2]), log(tm[3]), log(tm[4]),
                                          log(tm[5]), log(tm[6]))
    g = log_delta.shape[0] - 2
    if started:
        u, x = log_delta[g], log_delta[g + 1]
        best = log_delta[:g].max() if g else -math.inf
        for j in range(g):
            a, c = log_delta[j] + stay, u + u2g
            new[j] = max(a, c)
        c_goal, c_u, c_x = best + g2u, u + u2u, x + x2u
        new[g] = c_goal if (c_goal >= c_u and c_goal >= c_x) else max(c_u, c_x)
        new[g + 1] = max(u + u2x, x + x2x)
    else:
        new[:] = log_delta
    for j in range(g + 2):
        new[j] += log(b[j])
    top = new.max()
    if not top > -math.inf:
        return False
    for j in range(g + 2):
        log_delta[j] = new[j] - top
    return True


@njit(cache=True)
def follow_gaze(gt, gv, window, t, gaze, f):
    """Push the sample's unit gaze into the gaze window [start, end) of the last fixation_window seconds."""
    cut = t - f[FIXATION_WINDOW] - 1e-9
    while window[0] < window[1] and gt[window[0]] <= cut:
        window[0] += 1
    n = math.sqrt(gaze[0] * gaze[0] + gaze[1] * gaze[1] + gaze[2] * gaze[2])
    gt[window[1]] = t
    for i in range(3):
        gv[window[1], i] = gaze[i] / n
    window[1] += 1


@njit(cache=True)
def gaze_gates(gt, gv, window, head, goals, f, s):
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
    gaze_validation(goals, head, ahead / norm, s)
    top, k, _ = top_two(s)
    return resting, k if top > 0.0 else -1


@njit(cache=True)
def state(probs, log_delta, has_gaze, f, flags, gaze_state):
    """The reported state index (GoalEstimator._state_index; g: unknown, g + 1: irrational)."""
    g = probs.shape[0] - 2
    map_index = int(np.argmax(log_delta if flags[VITERBI] else probs))
    commit = f[COMMIT] if (has_gaze or math.isnan(f[COMMIT_NO_GAZE])) else f[COMMIT_NO_GAZE]
    if math.isnan(commit):
        return map_index
    top, k, _ = top_two(probs[:g])
    if top >= commit:
        return k
    if flags[FIXATION_GATE] and has_gaze:
        fix, heading = f[COMMIT_FIXATION], f[COMMIT_HEADING]
        low = min(fix if not math.isnan(fix) else math.inf, heading if not math.isnan(heading) else math.inf)
        if top >= low:
            gt, gv, window, head, goals, s = gaze_state
            resting, toward = gaze_gates(gt, gv, window, head, goals, f, s)
            if (not math.isnan(fix) and top >= fix and resting) or (not math.isnan(heading) and top >= heading
                                                                     and toward == k):
                return k
    return g if probs[g] >= probs[g + 1] else g + 1


@njit(cache=True)
def mode_state(recent, state):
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
def nearest(goals, point, f):
    """The goal nearest the point and whether the point is in its at-goal zone."""
    g = goals.shape[0]
    d = np.empty(g)
    for j in range(g):
        dx, dy, dz = point[0] - goals[j, 0], point[1] - goals[j, 1], point[2] - goals[j, 2]
        d[j] = math.sqrt(dx * dx + dy * dy + dz * dz)
    first, k, second = top_two(-d)
    first, second = -first, -second
    return k, first < f[NEAR_M] and first <= f[NEAR_RATIO] * second


@njit(cache=True)
def direction(goals, trail_p, trail, point, f, flags, extra):
    """Direction evidence (``kappa_dir``, GoalEstimator._direction_evidence) added into ``extra``:
    kappa_dir (cos θ_j - 1), θ_j between the hand's displacement since the oldest sample of the trail
    [start, end) and the direction from that sample to goal j; none below dir_min_m of displacement."""
    a = trail_p[trail[0]]
    dx, dy, dz = point[0] - a[0], point[1] - a[1], point[2] - a[2]
    if flags[DIR_PLANAR]:
        dz = 0.0
    length = math.sqrt(dx * dx + dy * dy + dz * dz)
    if length < f[DIR_MIN_M] or length <= 1e-12:
        return
    for j in range(goals.shape[0]):
        gx, gy = goals[j, 0] - a[0], goals[j, 1] - a[1]
        gz = 0.0 if flags[DIR_PLANAR] else goals[j, 2] - a[2]
        n = math.sqrt(gx * gx + gy * gy + gz * gz)
        cos = (dx * gx + dy * gy + dz * gz) / (length * n) if n > 1e-12 else 1.0
        extra[j] += f[KAPPA_DIR] * (cos - 1.0)


@njit(cache=True)
def origin_evidence(goals, trail_t, trail_p, trail, tk, point, moved, has_gaze, f, flags, origin, last_s, extra):
    """Evidence from where the reach started (``kappa_origin``, direction.Origin) added into ``extra``.
    The origin moves to the hand while it is slower than origin_speed over the trail [start, end) (and
    nothing is added then); on a motion update, the change of the snapshot S since the previous one."""
    a = trail_p[trail[0]]
    span = tk - trail_t[trail[0]]
    dx, dy, dz = point[0] - a[0], point[1] - a[1], point[2] - a[2]
    if math.isnan(origin[0]) or (span > 0 and math.sqrt(dx * dx + dy * dy + dz * dz) < f[ORIGIN_SPEED] * span):
        origin[:] = point
        last_s[:] = 0.0
        return
    if not moved:
        return
    ox, oy, oz = point[0] - origin[0], point[1] - origin[1], point[2] - origin[2]
    if flags[DIR_PLANAR]:
        oz = 0.0
    length = math.sqrt(ox * ox + oy * oy + oz * oz)
    add = flags[ORIGIN_WITH_GAZE] or not has_gaze
    for j in range(goals.shape[0]):
        gx, gy = goals[j, 0] - origin[0], goals[j, 1] - origin[1]
        gz = 0.0 if flags[DIR_PLANAR] else goals[j, 2] - origin[2]
        n = math.sqrt(gx * gx + gy * gy + gz * gz)
        cos = (ox * gx + oy * gy + oz * gz) / (length * n) if (n > 1e-12 and length > 1e-12) else 1.0
        snap = max(f[KAPPA_ORIGIN] * max(length - f[ORIGIN_MIN_M], 0.0) * (cos - 1.0), -f[ORIGIN_CAP])
        if add:
            extra[j] += snap - last_s[j]
        last_s[j] = snap
