"""Policies in the learning environment (hair.env): the numbers a learned policy has to beat, and how
fast the environment steps.

Every policy of hair.env.policies (the hand-written behaviours yield, assist and ignore, acting through
``auto``; a random one; ``avoid``, which goes where the worker is least likely to go) runs whole episodes
of the scenarios with an arm x seeds, headless, no recording. Per episode: the return, the goals reached,
the throughput (goals per minute), conflicts, contacts, safety violations, and the steps per second.

    python tools/bench_env.py [--seeds 0-4] [--jobs 2]     # docs/env_policies.csv, docs/env_summary.json
"""

from __future__ import annotations

import argparse
import csv
import json
import multiprocessing
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


import hair.env
from hair.bench.reaches import parse_seeds
from hair.env.policies import POLICIES, make_policy
from hair.progress import Progress
from hair.robot.supervisor import BEHAVIOURS

SCENARIOS = ("yield_random", "assist", "ssm_reach_across", "ssm_shared_goal", "ssm_lunge", "two_hands_yield")


def episode(job: tuple[str, str, int]) -> dict:
    """One episode of ``policy`` in ``scenario`` with ``seed``: its row."""
    scenario, policy, seed = job
    env = hair.env.load(scenario, seed=seed, behaviour=policy if policy in BEHAVIOURS else None)
    act = make_policy(policy, env, seed)
    t0 = time.perf_counter()
    ts = env.reset()
    total, steps = 0.0, 0
    while not ts.last():
        ts = env.step(act(ts.observation))
        total += ts.reward
        steps += 1
    wall = time.perf_counter() - t0
    s = env.task.summary()
    safety = s["safety"]
    return {"scenario": scenario, "policy": policy, "seed": seed, "steps": steps, "return": round(total, 4),
            "goals_reached": safety["goals_reached"], "throughput_per_min": safety["throughput_per_min"],
            "conflicts": s["robot"]["conflicts"], "contacts": safety["contacts"], "violations": safety["violations"],
            "steps_per_s": round(steps / wall, 1)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0-4")
    parser.add_argument("--scenarios", default=",".join(SCENARIOS))
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", default=str(ROOT / "docs"))
    args = parser.parse_args()
    jobs = [(sc, pol, seed) for sc in args.scenarios.split(",") for pol in POLICIES for seed in parse_seeds(args.seeds)]
    with multiprocessing.get_context("fork").Pool(args.jobs) as pool:
        bar = Progress(len(jobs), "episodes", label="bench env")
        rows = []
        for row in pool.imap(episode, jobs):
            rows.append(row)
            bar.update(len(rows))
    out = Path(args.out)
    with open(out / "env_policies.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    summary = {}
    print(f"\n{'policy':<8} {'return':>8} {'goals':>6} {'per min':>8} {'conflicts':>9} {'contacts':>8} {'violations':>10}"
          "   (means over scenarios x seeds)")
    for pol in POLICIES:
        mine = [r for r in rows if r["policy"] == pol]
        means = {k: round(statistics.fmean(r[k] for r in mine), 3) for k in
                 ("return", "goals_reached", "throughput_per_min", "conflicts", "contacts", "violations", "steps_per_s")}
        summary[pol] = {"episodes": len(mine), **means}
        print(f"{pol:<8} {means['return']:>8.2f} {means['goals_reached']:>6.2f} {means['throughput_per_min']:>8.2f} "
              f"{means['conflicts']:>9.2f} {means['contacts']:>8.2f} {means['violations']:>10.1f}")
    speeds = [r["steps_per_s"] for r in rows]
    summary["steps_per_s"] = {"median": statistics.median(speeds), "min": min(speeds), "max": max(speeds),
                              "target": 2000, "jobs": args.jobs}
    (out / "env_summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(f"\nsteps per second per episode (one process each, {args.jobs} at once): median "
          f"{summary['steps_per_s']['median']:.0f} (target 2000)\nwrote {out / 'env_policies.csv'} and {out / 'env_summary.json'}")


if __name__ == "__main__":
    main()
