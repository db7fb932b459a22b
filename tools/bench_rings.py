"""``hair`` beside the peers on variants of the ring proxy of issue 30's hidden reaches (one person's wrist
from a rest point to one of six table objects, 20 Hz, hand only; tools/bench_fair.py's ring_proxy, held-out
seed 6): the ring, its goals over 90 degrees instead of 150, a hand that lifts first (its way across the
table 30% of the reach late), two rows (every other goal at 0.7 of the radius), and a straighter ring (1 cm
bow, end points 1 and 1.5 cm off), and a wrist that stops 6 cm short of each object (as a second person's
wrist ends off the first person's mean end points, behind the fingers that grasp). Which of these the
hidden set is like is not known; a preset should not fall behind the peers on any of them.

    python tools/bench_rings.py            # writes docs/ring_variants.csv and prints the table of docs/real_motion.md
    python tools/bench_rings.py --ceiling  # writes docs/ring_ceilings.csv: each peer tuned on each variant
    python tools/bench_rings.py --calibrate  # writes docs/ring_calibration.csv: which ring the hidden peers fit

``--ceiling`` is the measure of what a variant allows, not a comparison: per variant, the earliest median
lock of each peer over a grid of its sharpness and of the commitment threshold, among the settings that
meet the hidden set's bounds on final accuracy and wrong commits (>= 0.97, <= 0.02), beside ``hair`` with a sharper
origin evidence for straight reaches (:data:`STRAIGHT`, not a preset). A setting tuned on one variant is
scored on every variant, so the table shows what it costs where reaches bow.

``--calibrate`` asks which ring reproduces the hidden set's figures (issue 30's table: cost inference @0.5
0.98 / 0.54 / 0.00, the angle filter @0.5 0.93 / 0.56 / 0.00, nearest goal @0.7 1.00 / 0.59 / 0.00, and
the preset before issue 30 0.90 / 0.76 / 0.00): over a grid of bow, lift, end-point scatter, span, noise
and a wrist stopping short, on the tuning seed (5, 200 reaches each), the distance sum |final - hidden| +
|lock - hidden| + 3 |wrong - hidden| over the four. The best fit is the *calibrated* variant.

Final accuracy / median lock fraction / wrong commits, reaches scored from their onset.
"""

from __future__ import annotations

import argparse
import csv
import itertools
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tools"))

from bench_fair import CALIBRATED, HAIR, HAIR_BEFORE_30, PEERS, measures, ring_proxy, timelines

from hair.bench.quality import ESTIMATORS, Entry

SEED = 6
VARIANTS = {
    "ring": {},
    "goals over 90 degrees": {"span": 90.0},
    "lifts first": {"lift": 0.3},
    "two rows": {"rows": True},
    "straighter": {"bow": 0.01, "bias": 0.01, "spread": 0.015},
    "stops 6 cm short": {"short": 0.06},
    "calibrated": CALIBRATED,
}
HIDDEN = [(f"{peer}@{thr:g}", ESTIMATORS[peer], thr, figures) for peer, thr, figures in (
    ("cost_inference", 0.5, (0.98, 0.54, 0.0)), ("angle_filter", 0.5, (0.93, 0.56, 0.0)),
    ("nearest_goal", 0.7, (1.0, 0.59, 0.0)))] + [(HAIR_BEFORE_30[0], HAIR_BEFORE_30[1], None, (0.90, 0.76, 0.0))]
"""The hidden set's figures (issue 30's table): name, estimator, threshold, final / lock / wrong."""
GRID = {"bow": (0.0, 0.01, 0.02, 0.03), "lift": (0.0, 0.15, 0.3), "scatter": ((0.01, 0.015), (0.02, 0.03), (0.03, 0.04)),
        "span": (150.0, 110.0), "noise": (0.005, 0.012), "short": (0.0, 0.045)}
"""The rings ``--calibrate`` tries (scatter: the end points' bias per goal and spread per reach [m])."""


STRAIGHT = {"min_step": 0.02, "kappa_origin": 200.0, "origin_cap": 6.0, "beta": 0.5, "commit_no_gaze": 0.6}
"""``hair`` with its origin evidence twice as sharp, updates every 2 cm and a lower commitment: what the
straighter ring allows it (the ``--ceiling`` table), not a preset."""
SHARPNESS = {"cost_inference": ("beta", (10, 15, 20, 30, 45, 70, 100)), "angle_filter": ("kappa", (1, 2, 3, 5, 8, 12))}
THRESHOLDS = (0.4, 0.5, 0.6, 0.7, 0.8, 0.9)


def score(data: dict, entry: Entry, thr: float | None) -> dict[str, tuple[float, float, float]]:
    """(final accuracy, median lock fraction, wrong commits) per variant, from the onset."""
    return {source: measures(reaches, timelines(reaches, entry, thr), True) for source, reaches in data.items()}


def ceilings(data: dict) -> list[dict]:
    """Per peer and variant, the setting that locks earliest within the bounds there, scored everywhere."""
    rows = []
    for peer, (knob, grid) in SHARPNESS.items():
        base = ESTIMATORS[peer].params
        tried = {(v, thr): score(data, Entry(peer, params={**base, knob: v}, peer=peer), thr)
                 for v in grid for thr in THRESHOLDS}
        for variant in data:
            fits = [(s[variant][1], key) for key, s in tried.items() if s[variant][0] >= 0.97 and s[variant][2] <= 0.02]
            if not fits:
                continue
            (v, thr) = min(fits)[1]
            rows += table_rows(f"{peer} {knob}={v:g}@{thr:g}, tuned on {variant}", tried[(v, thr)], data)
        print(peer, file=sys.stderr)
    sharper = score(data, Entry("hair", preset="hair", params=STRAIGHT), None)
    return rows + table_rows("hair, sharper for straight reaches", sharper, data)


def calibration() -> list[dict]:
    """Every ring of :data:`GRID` with the peers' figures on it and its distance to :data:`HIDDEN`."""
    rows = []
    for bow, lift, (bias, spread), span, noise, short in itertools.product(*GRID.values()):
        kw = {"bow": bow, "lift": lift, "bias": bias, "spread": spread, "span": span, "noise": noise, "short": short}
        data = ring_proxy(5, n=200, **kw)
        row, distance = dict(kw), 0.0
        for name, entry, thr, hidden in HIDDEN:
            got = measures(data, timelines(data, entry, thr), True)
            distance += sum(w * abs(a - b) for w, a, b in zip((1, 1, 3), got, hidden))
            row[name] = " / ".join(f"{x:.2f}" for x in got)
        rows.append({"distance": round(distance, 3), **row})
    return sorted(rows, key=lambda r: r["distance"])


def table_rows(name: str, scores: dict, data: dict) -> list[dict]:
    """The CSV rows of one estimator's scores, a row per variant."""
    return [{"estimator": name, "variant": source, "reaches": len(data[source]), "final_accuracy": round(f, 3),
             "median_lock_fraction": round(lock, 3), "wrong_commits": round(wrong, 3)}
            for source, (f, lock, wrong) in scores.items()]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ceiling", action="store_true", help="each peer tuned on each variant (ring_ceilings.csv)")
    parser.add_argument("--calibrate", action="store_true", help="which ring the hidden peers fit (ring_calibration.csv)")
    args = parser.parse_args()
    if args.calibrate:
        rows = calibration()
        write_csv(ROOT / "docs" / "ring_calibration.csv", rows)
        for r in rows[:10]:
            print(r)
        return
    data = {name: ring_proxy(SEED, **kw) for name, kw in VARIANTS.items()}
    if args.ceiling:
        rows = ceilings(data)
        names = list(dict.fromkeys(r["estimator"] for r in rows))
        path = ROOT / "docs" / "ring_ceilings.csv"
    else:
        rows, names = [], []
        for name, entry, thr in [HAIR, HAIR_BEFORE_30, *PEERS]:
            rows += table_rows(name, score(data, entry, thr), data)
            names.append(name)
            print(name, file=sys.stderr)
        path = ROOT / "docs" / "ring_variants.csv"
    write_csv(path, rows)
    print("| estimator | " + " | ".join(data) + " |")
    print("| --- |" + " --- |" * len(data))
    for name in names:
        cells = [next(r for r in rows if (r["estimator"], r["variant"]) == (name, v)) for v in data]
        print(f"| {name} | " + " | ".join(f"{c['final_accuracy']:.2f} / {c['median_lock_fraction']:.2f} / "
                                         f"{c['wrong_commits']:.2f}" for c in cells) + " |")


def write_csv(path: Path, rows: list[dict]) -> None:
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
