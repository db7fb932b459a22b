"""What eye gaze buys the estimator: the measured suite's held-out reaches with the hand alone, with the
head's forward axis as the gaze (the measured head: a median 36 degrees off the goal), and with an eye
tracker's gaze ray instead (:mod:`hair.human.eyes`: the saccade to the goal about the hand's onset, 1.5
degrees of fixation error, blinks). Scored from each reach's onset (final accuracy / median lock
fraction / wrong commits), on the reaches the suite gives a head (those with gaze) and on all of them.

    python tools/bench_eyes.py [--seeds 0-1]      # writes docs/eye_gaze.csv
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tools"))

from bench_fair import measures, timelines

from hair.bench.quality import ESTIMATORS, Entry
from hair.bench.reaches import HEAD, make_suites, parse_seeds
from hair.human.eyes import EYES
from hair.types import Observation


def with_gaze(reach, kind: str, rng: np.random.Generator):
    """The reach with the hand alone (``hand``), as the suite made it (``head``), or with eye gaze (``eyes``)."""
    obs = reach.observations
    if kind == "head":
        return reach
    if kind == "hand":
        return reach._replace(observations=tuple(Observation(o.t, o.hand) for o in obs))
    t = np.array([o.t for o in obs])
    origin = np.array(obs[0].head if obs[0].head is not None else HEAD, float)
    start = next(np.asarray(o.hand) for o in obs[reach.start:] if o.hand is not None)
    goal = np.asarray(next(g.position for g in reach.goals if g.id == reach.truth), float)
    gaze, seen = EYES.gaze(t, origin, start, goal, t[reach.start], rng)
    return reach._replace(observations=tuple(
        Observation(o.t, o.hand, origin if seen[k] else None, gaze[k] if seen[k] else None) for k, o in enumerate(obs)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0-1")
    args = parser.parse_args()
    suite = make_suites(1200, parse_seeds(args.seeds), "held-out")
    rng = np.random.default_rng(7)
    subsets = {"reaches with a head": [r for r in suite if r.condition.gaze], "all reaches": suite}
    entries = [("hair", Entry("hair", preset="hair"), None), ("gaze_only@0.9", ESTIMATORS["gaze_only"], 0.9),
               ("angle_filter_gaze@0.7", ESTIMATORS["angle_filter_gaze"], 0.7)]
    rows = []
    for subset, reaches in subsets.items():
        for kind in ("hand", "head", "eyes") if subset == "reaches with a head" else ("hand", "eyes"):
            variant = [with_gaze(r, kind, rng) for r in reaches]
            for name, entry, thr in entries:
                final, lock, wrong = measures(variant, timelines(variant, entry, thr), True)
                rows.append({"reaches": subset, "n": len(variant), "gaze": kind, "estimator": name,
                             "final_accuracy": round(final, 3), "median_lock_fraction": round(lock, 3),
                             "wrong_commits": round(wrong, 3)})
                print(subset, kind, name, rows[-1]["final_accuracy"], rows[-1]["median_lock_fraction"],
                      rows[-1]["wrong_commits"], file=sys.stderr)
    path = ROOT / "docs" / "eye_gaze.csv"
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print("| reaches | gaze | " + " | ".join(n for n, _, _ in entries) + " |")
    print("| --- | --- |" + " --- |" * len(entries))
    for subset in subsets:
        for kind in dict.fromkeys(r["gaze"] for r in rows if r["reaches"] == subset):
            cells = [next(r for r in rows if (r["reaches"], r["gaze"], r["estimator"]) == (subset, kind, n))
                     for n, _, _ in entries]
            print(f"| {subset} ({cells[0]['n']}) | {kind} | " + " | ".join(
                f"{c['final_accuracy']:.2f} / {c['median_lock_fraction']:.2f} / {c['wrong_commits']:.2f}" for c in cells) + " |")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
