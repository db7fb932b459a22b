"""Benchmark of the goal estimator (issue 2): per-update cost, flatness in the run's length, the gain
over re-decoding the whole sequence (the paper's expandable emission matrix), run() throughput, and
scaling in the number of goals. Prints a Markdown table for docs/benchmarks.md.

    python tools/bench_estimator.py
"""

from __future__ import annotations

import platform
import statistics
import time

import numpy as np

from hair.bench.reference import reference_model
from hair.estimation import GoalEstimator, Transition
from hair.types import Goal, Observation


def _goals(g: int, rng: np.random.Generator) -> list[Goal]:
    return [Goal(f"g{i}", rng.uniform([0.2, -0.6, 0.8], [0.8, 0.6, 0.9])) for i in range(g)]


def _stream(n: int, rng: np.random.Generator) -> list[Observation]:
    """A hand wandering about a point in front of the goals (mean-reverting, so the 1,000 updates before
    1e2 and before 1e5 see the same kind of motion and only the run's length differs), and a gaze."""
    centre, step = np.array([0.3, 0.0, 0.95]), rng.normal(0, 0.005, (n, 3))
    hands = np.empty((n, 3))
    h = centre.copy()
    for k in range(n):
        h = h + 0.02 * (centre - h) + step[k]
        hands[k] = h
    gaze = rng.normal(size=(n, 3)) + [1.0, 0.0, -0.5]
    return [Observation(k / 60, h, [0.0, 0.0, 1.5], f) for k, (h, f) in enumerate(zip(hands, gaze))]


def _update_times(est: GoalEstimator, obs: list[Observation]) -> np.ndarray:
    out = np.empty(len(obs))
    clock = time.perf_counter
    for k, o in enumerate(obs):
        t0 = clock()
        est.update(o)
        out[k] = clock() - t0
    return out


def _params_for(g: int) -> dict:
    return {} if g <= 19 else {"beta": 0.9 / g}


def main() -> None:
    rng = np.random.default_rng(0)
    rows: list[tuple[str, str]] = []
    goals3 = _goals(3, rng)
    obs = _stream(100_000, rng)

    # Flatness: median update time in the 1,000 updates ending at each run length; the best of three
    # passes, so that another process on this 2-core machine does not pass for a trend.
    medians: dict[str, float] = {}
    for validation in ("circle", "sphere"):
        # A throwaway estimator first: Python specialises the update's code over its first calls, and
        # that warm-up belongs to the interpreter, not to the run length of a fresh estimator.
        _update_times(GoalEstimator(goals3, preset="paper", validation=validation), obs[:2000])
        passes = [_update_times(GoalEstimator(goals3, preset="paper", validation=validation), obs) for _ in range(3)]
        med = {n: min(statistics.median(t[max(1, n - 1000) : n]) for t in passes) for n in (100, 10_000, 100_000)}
        for n, value in med.items():
            rows.append((f"update, g=3, {validation}, at run length {n:.0e}", f"{value * 1e6:.1f} us"))
        rows.append((f"update, g=3, {validation}: 1e5 / 1e2 ratio (flat: within 10%)", f"{med[100_000] / med[100]:.2f}"))
        medians[validation] = min(statistics.median(t[1:]) for t in passes)
    rows.append(("update, g=3, sphere, median over 1e5 updates (target <= 20 us)", f"{medians['sphere'] * 1e6:.1f} us"))

    # The paper's expandable emission matrix: every sample re-decodes the whole sequence.
    n = 10_000
    log_b = np.log(rng.dirichlet(np.ones(5), size=n))
    model = reference_model(np.r_[0.0, 0.0, 0.0, 1.0, 0.0], Transition(0.3, 0.05, 0.05, 0.1).matrix(3))
    reps = []
    for _ in range(20):
        t0 = time.perf_counter()
        model.decode(log_b, algorithm="viterbi")
        reps.append(time.perf_counter() - t0)
    redecode = statistics.median(reps)
    rows.append(("hmmlearn Viterbi re-decode of 1e4 samples (one paper-style update)", f"{redecode * 1e3:.2f} ms"))
    for validation, value in medians.items():
        rows.append((f"speed-up of one online update ({validation}) over re-decoding 1e4 samples (target >= 20x)",
                     f"{redecode / value:.0f}x"))

    # run() throughput.
    for validation in ("circle", "sphere"):
        best = 0.0
        for _ in range(3):
            est = GoalEstimator(goals3, preset="paper", validation=validation)
            t0 = time.perf_counter()
            est.run(obs)
            best = max(best, len(obs) / (time.perf_counter() - t0))
        rows.append((f"run() throughput, g=3, {validation} (target >= 100,000/s)", f"{best:,.0f} samples/s"))

    # Scaling in g.
    for g in (3, 30, 300):
        est = GoalEstimator(_goals(g, rng), preset="paper", validation="sphere", **_params_for(g))
        times = _update_times(est, obs[:5000])
        rows.append((f"update, g={g}, sphere, median", f"{statistics.median(times[1:]) * 1e6:.1f} us"))

    # The default preset, hair: its gaze, dwell and low-pass updates run sample by sample.
    for g in (3, 30):
        est = GoalEstimator(_goals(g, rng), preset="hair")
        times = _update_times(est, obs[:20_000])
        rows.append((f"update, g={g}, preset hair, median", f"{statistics.median(times[1:]) * 1e6:.1f} us"))
    est = GoalEstimator(goals3, preset="hair")
    t0 = time.perf_counter()
    est.run(obs)
    rows.append(("run() throughput, g=3, preset hair", f"{len(obs) / (time.perf_counter() - t0):,.0f} samples/s"))
    # Issue 30's target: hair's mean update with three goals, interleaved with paper's, best of three.
    best = {"paper": [], "hair": []}
    for _ in range(3):
        for preset in best:
            est = GoalEstimator(goals3, preset=preset)
            times = _update_times(est, obs[:20_000])
            best[preset].append(float(np.mean(times[2_000:])))
    rows.append(("update, g=3, mean, interleaved with paper, best of 3: hair (target <= 20 us)",
                 f"{min(best['hair']) * 1e6:.1f} us"))
    rows.append(("update, g=3, mean, interleaved with hair, best of 3: paper", f"{min(best['paper']) * 1e6:.1f} us"))

    print(f"machine: {platform.processor() or platform.machine()}, Python {platform.python_version()}, numpy {np.__version__}\n")
    print("| measure | value |\n| --- | --- |")
    for name, value in rows:
        print(f"| {name} | {value} |")


if __name__ == "__main__":
    main()
