"""Every scenario's real-time factor against bare ``mj_step`` of its own cell, measured interleaved.

For each scenario: ``hair run NAME --no-record`` in a fresh process (startup included: building the cell,
loading the compiled kernels; its summary's ``real_time_factor``), then, in this process, ``mj_step`` of
the same cell (the scenario's layout, timestep, ghost and hands; the arm's servos holding their targets)
for as many steps as the run simulated. Best of ``--rounds`` each, the two alternating, so a minute in
which the machine is slower slows both. The ratio is what the loop costs beyond the physics.

    python tools/bench_workcell.py [--scenarios a,b] [--rounds 3]   # writes docs/workcell_speed.csv
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import mujoco

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hair.loop import ClosedLoop, LoopOptions
from hair.progress import Progress
from hair.scenario import load_scenario, scenario_names


def bare(name: str, seconds: float) -> float:
    """Real-time factor of ``mj_step`` alone in the scenario's cell over ``seconds`` of simulated time."""
    scenario = dataclasses.replace(load_scenario(name), survey=None)  # the cell is the same without its survey
    cell = ClosedLoop(scenario, LoopOptions()).cell  # the run's own cell: layout, timestep, ghost, hands
    steps = max(int(seconds / scenario.physics_dt), 1)
    mujoco.mj_step(cell.model, cell.data, nstep=10)
    start = time.perf_counter()
    mujoco.mj_step(cell.model, cell.data, nstep=steps)
    return steps * scenario.physics_dt / (time.perf_counter() - start)


def run(name: str) -> dict:
    """``hair run NAME --no-record`` in a fresh process; its summary."""
    with tempfile.TemporaryDirectory() as d:
        subprocess.run([str(Path(sys.executable).parent / "hair"), "run", name, "--no-record", "--quiet", "-o", d],
                       check=True, capture_output=True, cwd=ROOT)
        return json.loads((Path(d) / "summary.json").read_text())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", default=None, help="comma-separated (default: all)")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    names = args.scenarios.split(",") if args.scenarios else scenario_names()
    bar = Progress(len(names) * args.rounds, "rounds", "workcell")
    rows = []
    for name in names:
        loops, physics, summary = [], [], None
        for _ in range(args.rounds):
            summary = run(name)
            loops.append(summary["real_time_factor"])
            physics.append(bare(name, summary["sim_time_s"]))
            bar.update()
        guarded = summary.get("safety", {}).get("mode") not in (None, "off")
        rows.append({"scenario": name, "arm": "robot" in summary, "layer": summary.get("safety", {}).get("mode", ""),
                     "sim_s": round(summary["sim_time_s"], 2), "loop_x": round(max(loops), 1),
                     "mj_step_x": round(max(physics), 1), "ratio": round(max(loops) / max(physics), 3),
                     "target": 0.5 if guarded else 0.6})
    path = ROOT / "docs" / "workcell_speed.csv"
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print(f"machine: {platform.machine()}, Python {platform.python_version()}, MuJoCo {mujoco.__version__}")
    print("| scenario | layer | simulated [s] | loop [x real time] | bare mj_step [x] | ratio | target |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        print(f"| {r['scenario']} | {r['layer'] or '-'} | {r['sim_s']} | {r['loop_x']} | {r['mj_step_x']} | {r['ratio']:.2f} | {r['target']} |")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
