"""Hand actions measured: per-sample accuracy of the classifier on the workcell hand's poses under
keypoint noise, the stop gesture's latencies over seeds, and false stop gestures in the other scenarios.
Prints Markdown tables for docs/robot.md (hand actions).

    python tools/bench_actions.py [--samples 500] [--seeds 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from hair.estimation.actions import ActionClassifier
from hair.runner import run_scenario
from hair.scenario import load_scenario
from hair.sim.layout import load_layout
from hair.sim.workcell import posed_hand
from hair.types import ACTIONS

NOISES_M = (0.0, 0.003, 0.005, 0.0075, 0.01)


def _pose_keypoints() -> dict[str, tuple[np.ndarray, np.ndarray]]:
    layout = load_layout("paper_arc")
    return {name: posed_hand(layout, name, over="cube") for name in ACTIONS}


def _median(xs):
    xs = [x for x in xs if x is not None]
    return f"{statistics.median(xs):.3f} s" if xs else "n/a"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--samples", type=int, default=500)
    parser.add_argument("--seeds", type=int, default=5)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    clf = ActionClassifier()
    poses = _pose_keypoints()
    print("per-sample accuracy (no hold), keypoint noise per coordinate:\n")
    print("| pose | " + " | ".join(f"{n * 1000:g} mm" for n in NOISES_M) + " |")
    print("| --- |" + " --- |" * len(NOISES_M))
    for name, (kp, head) in poses.items():
        cells = []
        for noise in NOISES_M:
            noisy = kp[None] + rng.normal(0.0, noise, (args.samples, 21, 3))
            hits = [clf.labels[int(np.argmax(clf.probabilities(x, head)))] == name for x in noisy]
            cells.append(f"{np.mean(hits):.3f}")
        print(f"| {name} | " + " | ".join(cells) + " |")

    shown, rest, total, stops = [], [], [], 0
    for seed in range(args.seeds):
        s = run_scenario(load_scenario("stop_gesture"), seed=seed, record=False).summary
        robot = s["robot"]
        stops += len(robot["gesture_stops"])
        shown += s["action_latency_s"]["stop"]
        rest += robot["gesture_stop_latency_s"]
        total += [None if a is None or b is None else a + b for a, b in zip(s["action_latency_s"]["stop"], robot["gesture_stop_latency_s"])]
    flinch = []
    for seed in range(args.seeds):
        s = run_scenario(load_scenario("flinch"), seed=seed, record=False).summary
        flinch += s["robot"]["gesture_stop_latency_s"]
    false = {}
    for name in ("paper_test1", "paper_test2", "paper_test3", "tracking_loss", "yield_random", "assist"):
        s = run_scenario(load_scenario(name), seed=0, record=False).summary
        false[name] = sum(1 for seg in s["actions"] if seg[2] == "stop")
    print(f"\nstop_gesture, seeds 0..{args.seeds - 1} (3 mm keypoint noise), {stops} gestures:\n")
    print("| measure | value |\n| --- | --- |")
    print(f"| gesture starts -> classified stop, median | {_median(shown)} |")
    print(f"| classified stop -> arm at rest, median | {_median(rest)} |")
    print(f"| gesture starts -> arm at rest, median | {_median(total)} |")
    shown_flinch = ", ".join("never" if x is None else f"{x:.3f}" for x in flinch)
    print(f"| flinch (hand snatched back) -> arm at rest, per seed (0: the arm was not moving) | {shown_flinch} s |")
    print(f"| stop gestures or flinches seen in paper_test1-3, tracking_loss, yield_random, assist | {sum(false.values())} |")
    kp, head = poses["open"]
    clock = time.perf_counter
    times = []
    for k in range(5000):
        t0 = clock()
        clf.update(k / 60, kp, head)
        times.append(clock() - t0)
    print(f"| ActionClassifier.update, median over 5,000 samples | {statistics.median(times) * 1e6:.1f} us |")


if __name__ == "__main__":
    main()
