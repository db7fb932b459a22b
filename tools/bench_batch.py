"""The batch estimator against the per-sample path: samples per second over the reach suite, each preset.

The reach suite's one-hand reaches (1200 conditions, both halves; 3 to 8 goals, 20 to 90 Hz, mostly 0.6 to
2.5 s reaches) run three ways per preset: ``GoalEstimator.update`` sample by sample, ``GoalEstimator.run``
per trace (``update`` for traces this short: it takes the compiled kernel from 20,000 samples on), and
``run_batch`` over all traces; and the quality benchmark's evaluation of the ``hair`` preset alone (what ``hair tune`` runs per
trial), batched and not. One process; CPU time, each the best of three rounds, the three ways interleaved.

    python tools/bench_batch.py        # writes docs/batch_speed.json
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np

from hair.bench import quality
from hair.bench.reaches import make_suite
from hair.estimation import GoalEstimator
from hair.estimation.batch import run_batch

ROUNDS = 3


def best_of(fn, repeat: int = 3) -> float:
    """The least CPU time of this process over ``repeat`` calls [s] (CPU time, not wall: this machine's
    wall clock also counts the time a busy host takes the core away)."""
    times = []
    for _ in range(repeat):
        t = time.process_time()
        fn()
        times.append(time.process_time() - t)
    return min(times)


def main() -> None:
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args()  # --help, and no stray argument
    suite = make_suite(1200, 0)
    traces = [(r.goals, r.observations) for r in suite if r.observations[0].left_hand is None]
    n = sum(len(o) for _, o in traces)
    out = {"machine": f"{platform.machine()}, Python {platform.python_version()}, numpy {np.__version__}",
           "traces": len(traces), "samples": n, "presets": {}}
    for preset in ("hair", "paper", "unity"):
        ways = {"update": lambda p=preset: [list(map(GoalEstimator(g, p).update, o)) for g, o in traces],
                "run": lambda p=preset: [GoalEstimator(g, p).run(o) for g, o in traces],
                "batch": lambda p=preset: run_batch(traces, p)}
        best = {way: math.inf for way in ways}
        for _ in range(ROUNDS):  # interleaved, so that a slow spell of the machine slows all three alike
            for way, fn in ways.items():
                best[way] = min(best[way], best_of(fn, 1))
        update, run, batch = best["update"], best["run"], best["batch"]
        row = {"update_samples_per_s": round(n / update), "run_samples_per_s": round(n / run),
               "batch_samples_per_s": round(n / batch), "batch_over_update": round(update / batch, 2),
               "batch_over_run": round(run / batch, 2)}
        out["presets"][preset] = row
        print(preset, row, flush=True)
    reaches = make_suite(1200, 0, "tune")
    entry = [quality.ESTIMATORS["hair"]]
    timings = {}
    for batched in (False, True):
        quality.BATCH = batched
        timings[batched] = best_of(lambda: quality.evaluate(reaches, entry), 1)
    out["quality_hair_tune_half_s"] = {"per_reach": round(timings[False], 2), "batched": round(timings[True], 2),
                                       "speedup": round(timings[False] / timings[True], 2), "reaches": len(reaches)}
    print(out["quality_hair_tune_half_s"])
    path = ROOT / "docs" / "batch_speed.json"
    path.write_text(json.dumps(out, indent=2) + "\n")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
