"""How `hair sweep` scales: N runs of paper_test1 (seeds 0..N-1, recordings off) with --jobs 1 and
--jobs 2 on the local backend, and on a local Ray with 2 CPUs when Ray is installed; the overhead per
run (a run's wall time in the sweep, and the sweep's, against the run's own time in its summary);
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

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=200)
    args = parser.parse_args()
    spec = SweepSpec("scaling", ("paper_test1",), {}, tuple(range(args.runs)))
    result = {"runs": args.runs, "scenario": "paper_test1"}
    try:
        import ray  # noqa: F401
        backends = (("local", 1), ("local", 2), ("ray", 2))
    except ImportError:
        backends = (("local", 1), ("local", 2))
    for backend, jobs in backends:
        out = Path(tempfile.mkdtemp(prefix=f"sweep_scaling_{backend}_{jobs}_"))
        start = time.perf_counter()
        rows = run_sweep(spec, out, backend=backend, jobs=jobs, progress=True)
        wall = time.perf_counter() - start
        own = [r["wall_time_s"] for r in rows]
        spent = [r["run_wall_s"] for r in rows]
        overhead = [(s - o) / o for s, o in zip(spent, own)]
        key = f"jobs_{jobs}" if backend == "local" else f"ray_{jobs}"
        result[key] = {
            "wall_s": round(wall, 2), "ok": sum(r["status"] == "ok" for r in rows),
            "run_own_s_mean": round(statistics.fmean(own), 4),
            "overhead_in_process_mean": round(statistics.fmean(overhead), 4),
            "overhead_total_share": round((wall * jobs - sum(own)) / sum(own), 4),
        }
        shutil.rmtree(out)
        print(key, result[key], flush=True)
    result["speedup_jobs_2"] = round(result["jobs_1"]["wall_s"] / result["jobs_2"]["wall_s"], 3)
    if "ray_2" in result:  # wall time includes starting the local Ray
        result["ray_over_pool"] = round(result["ray_2"]["wall_s"] / result["jobs_2"]["wall_s"], 3)
    (DOCS / "sweep_scaling.json").write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result, indent=2))
