"""The robot behaviours measured (issue 4): conflicts with and without the estimator, stop latency,
assist latency, and the real-time factor of yield_random, over several seeds; and conflicts with both
hands (two_hands_yield) with and without the arm keeping away from the goals a hand is at
(``RobotConfig.avoid_hands``). Prints a Markdown table.

    python tools/bench_robot.py [--seeds 20]
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics

from hair.runner import run_scenario
from hair.scenario import load_scenario


def _median(values):
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else float("nan")


def _spread(values) -> str:
    """Median, count and range of the measured values (None: not measured), as the table prints them."""
    values = [v for v in values if v is not None]
    if not values:
        return "none measured"
    return f"{statistics.median(values):.3f} s (median of {len(values)}; {min(values):.3f} to {max(values):.3f} s)"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, default=20)
    args = parser.parse_args()
    seeds = range(args.seeds)
    rows = {}
    both = load_scenario("two_hands_yield")
    runs = {name: load_scenario(name) for name in ("yield_random", "ignore_baseline", "assist")}
    runs["two_hands_yield"] = both
    runs["two_hands_yield, hands not avoided"] = dataclasses.replace(
        both, robot=dataclasses.replace(both.robot, avoid_hands=False))
    for name, sc in runs.items():
        rows[name] = [run_scenario(sc, seed=s).summary for s in seeds]
        print(f"ran {name} x {args.seeds}", flush=True)
    conflicts = {n: [s["robot"]["conflicts"] for s in rows[n]] for n in rows}
    stop = [x for s in rows["yield_random"] for x in s["robot"]["stop_latency_s"]]
    assist = [x for s in rows["assist"] for x in s["robot"]["assist_latency_s"]]
    rtf = [s["real_time_factor"] for s in rows["yield_random"]]
    min_dist = {n: min(s["robot"]["min_hand_robot_distance_m"] for s in rows[n]) for n in rows}
    print(f"\nseeds 0..{args.seeds - 1}, the same scripted worker for yield_random and ignore_baseline\n")
    print("| measure | value |\n| --- | --- |")
    print(f"| conflicts, yield_random (estimator on), per seed | {conflicts['yield_random']} (total {sum(conflicts['yield_random'])}) |")
    print(f"| conflicts, ignore_baseline (blind arm), per seed | {conflicts['ignore_baseline']} (total {sum(conflicts['ignore_baseline'])}) |")
    print(f"| conflicts with either hand, two_hands_yield, per seed | {conflicts['two_hands_yield']} "
          f"(total {sum(conflicts['two_hands_yield'])}) |")
    print(f"| the same, the arm blind to where the hands are (avoid_hands off) | "
          f"{conflicts['two_hands_yield, hands not avoided']} (total {sum(conflicts['two_hands_yield, hands not avoided'])}) |")
    print(f"| closest hand-to-arm distance, yield / ignore | {min_dist['yield_random'] * 100:.1f} cm / {min_dist['ignore_baseline'] * 100:.1f} cm |")
    print(f"| stop latency (lock on the arm's goal -> arm at rest) | {_spread(stop)} |")
    print(f"| assist latency (lock -> arm at the worker's goal, incl. {rows['assist'][0]['robot']['preview_s']} s preview) | {_spread(assist)} |")
    print(f"| real-time factor of yield_random, median | {statistics.median(rtf):.1f}x |")
    print(f"| tracking error max (yield_random) | {max(s['robot']['tracking_error_max_rad'] for s in rows['yield_random']) * 1e3:.1f} mrad, "
          f"{max(s['robot']['tool_tracking_error_max_m'] for s in rows['yield_random']) * 1e3:.1f} mm at the tool |")


if __name__ == "__main__":
    main()
