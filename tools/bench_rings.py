"""``hair`` beside the peers on variants of the ring proxy of issue 30's hidden reaches (one person's wrist
from a rest point to one of six table objects, 20 Hz, hand only; tools/bench_fair.py's ring_proxy, held-out
seed 6): the ring, its goals over 90 degrees instead of 150, a hand that lifts first (its way across the
table 30% of the reach late), two rows (every other goal at 0.7 of the radius), and a straighter ring (1 cm
bow, end points 1 and 1.5 cm off), and a wrist that stops 6 cm short of each object (as a second person's
wrist ends off the first person's mean end points, behind the fingers that grasp). Which of these the
hidden set is like is not known; a preset should not fall behind the peers on any of them.

    python tools/bench_rings.py        # writes docs/ring_variants.csv and prints the table of docs/real_motion.md

Final accuracy / median lock fraction / wrong commits, reaches scored from their onset.
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tools"))

from bench_fair import HAIR, HAIR_BEFORE_30, PEERS, measures, ring_proxy, timelines

SEED = 6
VARIANTS = {
    "ring": {},
    "goals over 90 degrees": {"span": 90.0},
    "lifts first": {"lift": 0.3},
    "two rows": {"rows": True},
    "straighter": {"bow": 0.01, "bias": 0.01, "spread": 0.015},
    "stops 6 cm short": {"short": 0.06},
}


def main() -> None:
    data = {name: ring_proxy(SEED, **kw) for name, kw in VARIANTS.items()}
    estimators = [HAIR, HAIR_BEFORE_30, *PEERS]
    rows = []
    for name, entry, thr in estimators:
        for source, reaches in data.items():
            f, lock, wrong = measures(reaches, timelines(reaches, entry, thr), True)
            rows.append({"estimator": name, "variant": source, "reaches": len(reaches), "final_accuracy": round(f, 3),
                         "median_lock_fraction": round(lock, 3), "wrong_commits": round(wrong, 3)})
        print(name, file=sys.stderr)
    path = ROOT / "docs" / "ring_variants.csv"
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print("| estimator | " + " | ".join(data) + " |")
    print("| --- |" + " --- |" * len(data))
    for name, _, _ in estimators:
        cells = [next(r for r in rows if (r["estimator"], r["variant"]) == (name, v)) for v in data]
        print(f"| {name} | " + " | ".join(f"{c['final_accuracy']:.2f} / {c['median_lock_fraction']:.2f} / "
                                         f"{c['wrong_commits']:.2f}" for c in cells) + " |")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
