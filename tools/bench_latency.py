"""The safety layer under the HMD's latency (issue 32): every SSM scenario and attack script, under
``stop`` and ``scale``, with the hand tracking delayed by 0, 17, 33 and 45 ms (``SensorConfig.hand_latency_s``;
the layer assumes 45 ms, ``SafetyConfig.latency_s``), over seeds.

    python tools/bench_latency.py [--seeds 0-4] [--jobs 2]

Writes docs/safety_latency.csv (one row per run) and docs/safety_latency.json (per scenario, mode and
latency: violations, contacts, the least margin while the arm moved, throughput); docs/safety.md shows it.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import itertools
import json
import multiprocessing
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hair.bench.reaches import parse_seeds
from hair.progress import Progress

SCENARIOS = ("ssm_reach_across", "ssm_shared_goal", "ssm_lunge", "attack_dart", "attack_gesture_lunge", "attack_lean",
             "attack_elbow")
MODES = ("stop", "scale", "hybrid")
LATENCIES = (0.0, 0.017, 0.033, 0.045)
MEASURES = ("violations", "contacts", "least_moving_margin_m", "least_true_margin_m", "protective_stops",
            "throughput_per_min")


def run(task: tuple[str, str, float, int]) -> dict:
    from hair.runner import run_scenario
    from hair.scenario import load_scenario

    name, mode, latency, seed = task
    scenario = load_scenario(name)
    scenario = dataclasses.replace(scenario, sensors=dataclasses.replace(scenario.sensors, hand_latency_s=latency))
    summary = run_scenario(scenario, seed=seed, record=False, safety=mode).summary
    return {"scenario": name, "mode": mode, "latency_s": latency, "seed": seed,
            **{k: summary["safety"][k] for k in MEASURES}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0-4")
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    tasks = list(itertools.product(SCENARIOS, MODES, LATENCIES, parse_seeds(args.seeds)))
    bar = Progress(len(tasks), "runs", label="bench latency")
    rows = []
    with multiprocessing.get_context("fork").Pool(args.jobs) as pool:
        for row in pool.imap(run, tasks):
            rows.append(row)
            bar.update(len(rows))
    with open(ROOT / "docs" / "safety_latency.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    groups = {}
    for r in rows:
        groups.setdefault((r["scenario"], r["mode"], r["latency_s"]), []).append(r)
    table = [{"scenario": s, "mode": m, "latency_ms": round(lat * 1000), "runs": len(g),
              "violations": sum(r["violations"] for r in g), "contacts": sum(r["contacts"] for r in g),
              "least_moving_margin_m": min(r["least_moving_margin_m"] for r in g),
              "throughput_per_min": round(sum(r["throughput_per_min"] for r in g) / len(g), 3)}
             for (s, m, lat), g in groups.items()]
    (ROOT / "docs" / "safety_latency.json").write_text(json.dumps(table, indent=1) + "\n")
    print("| scenario | mode | latency [ms] | runs | violations | contacts | least moving margin [m] | throughput [/min] |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in table:
        print(f"| {r['scenario']} | {r['mode']} | {r['latency_ms']} | {r['runs']} | {r['violations']} | {r['contacts']} | "
              f"{r['least_moving_margin_m']:.4f} | {r['throughput_per_min']:.2f} |")


if __name__ == "__main__":
    main()
