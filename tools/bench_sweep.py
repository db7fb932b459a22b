"""How `hair sweep` scales: N runs of paper_test1 (seeds 0..N-1, recordings off) with --jobs 1 and
--jobs 2 on the local backend, and on a local Ray with 2 CPUs when Ray is installed; the overhead per
run (a run's wall time in the sweep, and the sweep's, against the run's own time: the `run_scenario` call,
as `hair run` spends it, with the run's own files; the sweep's part is the rest: spawning and handing
runs to workers, the run folder, reading the scenario, the result row and table);
figures to docs/sweep_scaling.json.

    python tools/bench_sweep.py [--runs 200]
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import tempfile
import time
from pathlib import Path

from hair.sweep import SweepSpec, run_sweep

DOCS = Path(__file__).resolve().parents[1] / "docs"


def _memory(rows: list[dict]) -> dict:
    """Each worker's resident memory after its first run and after its last [MB], and the most any
    worker grew between them (workers by pid, runs in the order they were handed out)."""
    by_pid: dict[int, list[float]] = {}
    for r in rows:
        if r.get("worker_rss_mb") is not None:
            by_pid.setdefault(r["worker_pid"], []).append(r["worker_rss_mb"])
    if not by_pid:
        return {}
    grew = [v[-1] - v[0] for v in by_pid.values() if len(v) > 1]
    return {"workers": len(by_pid), "rss_first_run_mb_max": max(v[0] for v in by_pid.values()),
            "rss_last_run_mb_max": max(v[-1] for v in by_pid.values()),
            "rss_growth_mb_max": round(max(grew), 1) if grew else None}

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=200)
    parser.add_argument("--only", choices=("local", "ray"), help="measure one backend, keep the other's figures")
    args = parser.parse_args()
    spec = SweepSpec("scaling", ("paper_test1",), {}, tuple(range(args.runs)))
    result = {"runs": args.runs, "scenario": "paper_test1"}
    if args.only and (DOCS / "sweep_scaling.json").exists():
        result = json.loads((DOCS / "sweep_scaling.json").read_text())
    try:
        import ray
        backends = [("local", 1), ("local", 2), ("ray", 2)]
    except ImportError:
        backends = [("local", 1), ("local", 2)]
    for backend, jobs in [b for b in backends if args.only in (None, b[0])]:
        out = Path(tempfile.mkdtemp(prefix=f"sweep_scaling_{backend}_{jobs}_"))
        ray_start = None
        if backend == "ray":  # a cluster is up before a sweep is sent to it: its start is timed apart
            began = time.perf_counter()
            ray.init(num_cpus=jobs, include_dashboard=False, log_to_driver=False, configure_logging=False)
            ray_start = round(time.perf_counter() - began, 2)
        start = time.perf_counter()
        rows = run_sweep(spec, out, backend=backend, jobs=jobs, progress=True)
        wall = time.perf_counter() - start
        own = [r["run_s"] for r in rows]  # the run as `hair run` spends it: build, loop, its own files
        spent = [r["run_wall_s"] for r in rows]  # ... and the sweep's part: its folder, the scenario, result.json
        overhead = [(s - o) / o for s, o in zip(spent, own)]
        key = f"jobs_{jobs}" if backend == "local" else f"ray_{jobs}"
        result[key] = {
            "wall_s": round(wall, 2), "ok": sum(r["status"] == "ok" for r in rows),
            "run_own_s_mean": round(statistics.fmean(own), 4),
            "run_loop_s_mean": round(statistics.fmean(r["wall_time_s"] for r in rows), 4),
            "overhead_in_process_mean": round(statistics.fmean(overhead), 4),
            "overhead_total_share": round((wall * jobs - sum(own)) / sum(own), 4),
            **_memory(rows),
        }
        if ray_start is not None:
            result[key]["ray_start_s"] = ray_start
            ray.shutdown()
        shutil.rmtree(out)
        print(key, result[key], flush=True)
    result["speedup_jobs_2"] = round(result["jobs_1"]["wall_s"] / result["jobs_2"]["wall_s"], 3)
    if "ray_2" in result:  # a running local Ray; its start is ray_start_s
        result["ray_over_pool"] = round(result["ray_2"]["wall_s"] / result["jobs_2"]["wall_s"], 3)
    (DOCS / "sweep_scaling.json").write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result, indent=2))
