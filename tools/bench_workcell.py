"""Real-time factor of a scenario headless with the estimator on (issue 3), and where the wall time goes.

Runs the scenario several times and reports the best run (the least disturbed by other processes on the
machine) plus the median, with the split between physics, sensors, estimator, script and the rest.

    python tools/bench_workcell.py [--scenario paper_test3] [--runs 5]
"""

from __future__ import annotations

import argparse
import platform
import statistics

import mujoco

from hair.runner import run_scenario
from hair.scenario import load_scenario


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenario", default="paper_test3")
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()
    scenario = load_scenario(args.scenario)
    summaries = [run_scenario(scenario, seed=0).summary for _ in range(args.runs)]
    best = max(summaries, key=lambda s: s["real_time_factor"])
    rtfs = [s["real_time_factor"] for s in summaries]
    print(f"machine: {platform.machine()}, Python {platform.python_version()}, MuJoCo {mujoco.__version__}")
    print(f"{args.scenario}: {best['sim_time_s']:.2f} s simulated, physics dt {best['physics_dt_s'] * 1e3:g} ms, "
          f"HMD {best['sensors']['rate_hz']:g} Hz\n")
    print("| measure | value |\n| --- | --- |")
    print(f"| real-time factor, best of {args.runs} (target >= 50x) | {best['real_time_factor']:.1f}x |")
    print(f"| real-time factor, median of {args.runs} | {statistics.median(rtfs):.1f}x |")
    wall = best["wall_time_s"]
    for part, seconds in best["timing_s"].items():
        print(f"| wall time in {part} | {seconds * 1e3:.1f} ms ({100 * seconds / wall:.0f}%) |")


if __name__ == "__main__":
    main()
