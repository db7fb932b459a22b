"""The safety layer's ``hybrid`` mode (SSM, and power and force limiting inside S_p) beside ``off`` and
``scale``, on every scenario with an arm: violations, contacts (with the arm moving, above the body
region's permissible speed, on the head), protective stops and throughput, per scenario and mode.

    python tools/bench_hybrid.py [--seeds 0-2]

Writes docs/safety_hybrid.csv and prints the table of docs/safety.md ("Power and force limiting").
"""

from __future__ import annotations

import argparse
import csv
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hair.bench.reaches import parse_seeds
from hair.progress import Progress
from hair.scenario import load_scenario, scenario_names

MODES = ("off", "scale", "hybrid")
KEYS = ("violations", "contacts", "contacts_arm_moving", "contacts_above_permissible", "head_contacts",
        "protective_stops", "goals_reached", "throughput_per_min")


def one(job: tuple[str, str, int]) -> dict:
    from hair.runner import run_scenario

    name, mode, seed = job
    s = run_scenario(load_scenario(name), seed=seed, record=False, safety=mode).summary["safety"]
    return {"scenario": name, "mode": mode, "seed": seed, **{k: s[k] for k in KEYS}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0-2")
    args = parser.parse_args()
    names = [n for n in scenario_names() if load_scenario(n).robot is not None]
    jobs = [(n, m, s) for n in names for m in MODES for s in parse_seeds(args.seeds)]
    rows = []
    bar = Progress(len(jobs), "runs", "hybrid")
    with ProcessPoolExecutor(2) as pool:
        for row in pool.map(one, jobs):
            rows.append(row)
            bar.update()
    path = ROOT / "docs" / "safety_hybrid.csv"
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print("| scenario | " + " | ".join(MODES) + " |")
    print("| --- |" + " --- |" * len(MODES))
    for n in names:
        cells = []
        for m in MODES:
            rs = [r for r in rows if (r["scenario"], r["mode"]) == (n, m)]
            total = {k: sum(r[k] for r in rs) for k in KEYS[:-1]}
            rate = sum(r["throughput_per_min"] or 0.0 for r in rs) / len(rs)
            cells.append(f"{total['violations']} / {total['contacts_arm_moving']} ({total['contacts_above_permissible']}, "
                         f"{total['head_contacts']}) / {total['protective_stops']} / {rate:.1f}")
        print(f"| {n} | " + " | ".join(cells) + " |")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
