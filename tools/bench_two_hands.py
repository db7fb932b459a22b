"""Both hands on the reach suite: the same reaches made with the left hand or the right (seeded coin),
the other hand resting at its side with the same tracking noise.

Scores, on one split, the `hair` preset three ways: one hand on the original one-hand reaches (the
reference), TwoHandEstimator on the two-hand version, and GoalEstimator on the two-hand version with
only the right hand given (what a one-hand estimator sees when the left hand reaches). Then the median
time of one update, one hand against two, over 5,000 samples of a 60 Hz trace with gaze.

    python tools/bench_two_hands.py [--split held-out] [--seed 0]
"""

from __future__ import annotations

import argparse

import numpy as np

from hair.bench.quality import Entry, evaluate, summarise
from hair.bench.reaches import REST, Reach, make_suite
from hair.estimation import GoalEstimator, TwoHandEstimator
from hair.types import Observation

REST_LEFT = REST * np.array([1.0, -1.0, 1.0])  # the left hand rests mirrored at the worker's left side


def _two_handed(reach: Reach, left: bool, rng: np.random.Generator) -> tuple[Reach, Reach]:
    """The reach made with the left hand (``left``) or the right, the other hand resting: once with both
    hands given, once with the right hand alone."""
    noise = reach.condition.noise
    both, right_only = [], []
    for o in reach.observations:
        rest = (REST if left else REST_LEFT) + rng.normal(0.0, noise, 3)
        right, other = (rest, o.hand) if left else (o.hand, rest)
        both.append(Observation(o.t, right, o.head, o.gaze, left_hand=other))
        right_only.append(Observation(o.t, right, o.head, o.gaze))
    return reach._replace(observations=tuple(both)), reach._replace(observations=tuple(right_only))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--split", default="held-out", choices=("tune", "held-out"))
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    suite = make_suite(split=args.split)
    rng = np.random.default_rng(args.seed)
    lefts = rng.random(len(suite)) < 0.5
    pairs = [_two_handed(r, bool(left), rng) for r, left in zip(suite, lefts)]
    hair = Entry("hair", preset="hair")
    runs = {
        "one hand, original reaches": suite,
        "TwoHandEstimator, either hand reaching": [both for both, _ in pairs],
        "GoalEstimator, right hand only given": [right for _, right in pairs],
    }
    print(f"{args.split} half: {len(suite)} reaches, {int(lefts.sum())} of them with the left hand\n")
    print("| estimator, reaches | reaches | final accuracy | median lock fraction | wrong commits |")
    print("| --- | --- | --- | --- | --- |")
    results = {}
    for name, reaches in runs.items():
        rows = results[name] = evaluate(reaches, [hair])
        for group, picked in (("all", rows), ("left hand", [r for r, left in zip(rows, lefts) if left])):
            s = summarise(picked)[0]
            print(f"| {name}: {group} | {s['reaches']} | {s['final_accuracy']:.3f} | {s['median_lock_fraction']:.3f} "
                  f"| {s['wrong_commits']:.3f} |")
    keys = ("final", "lock_fraction", "wrong_commit")
    one, two = results["one hand, original reaches"], results["TwoHandEstimator, either hand reaching"]
    same = sum(all(a[k] == b[k] for k in keys) for a, b in zip(one, two))
    print(f"\nreaches scored exactly as the one-hand original (final estimate, lock fraction, wrong commit): "
          f"{same} of {len(one)}")
    for k, (a, b) in enumerate(zip(one, two)):
        if any(a[key] != b[key] for key in keys):
            print(f"  reach {k} ({'left' if lefts[k] else 'right'} hand): one hand {a['final']} lock {a['lock_fraction']:.2f}"
                  f"{' wrong' * a['wrong_commit']}, two hands {b['final']} lock {b['lock_fraction']:.2f}"
                  f"{' wrong' * b['wrong_commit']}")
    times = _update_times(suite[0].goals)
    print(f"update, median of 5,000: GoalEstimator {times[0]:.1f} us, TwoHandEstimator {times[1]:.1f} us "
          f"({times[1] / times[0]:.1f}x)")


def _update_times(goals) -> tuple[float, float]:
    """Median time of one update [us], one hand and two, on the same samples (both hands near rest)."""
    import statistics
    import time

    rng = np.random.default_rng(0)
    head, gaze = np.array([0.05, 0.0, 1.55]), np.array([1.0, 0.0, -0.5])
    obs = [Observation(k / 60, REST + rng.normal(0, 0.005, 3), head, gaze, left_hand=REST_LEFT + rng.normal(0, 0.005, 3))
           for k in range(5000)]
    out = []
    for cls in (GoalEstimator, TwoHandEstimator):
        est, ts = cls(goals), []
        for o in obs:
            t0 = time.perf_counter()
            est.update(o)
            ts.append(time.perf_counter() - t0)
        out.append(statistics.median(ts) * 1e6)
    return out[0], out[1]


if __name__ == "__main__":
    main()
