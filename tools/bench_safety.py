"""The safety benchmark for the docs: ``hair bench safety`` over seeds 0-19, written to docs/
(safety_runs.csv, safety_summary.json, safety_throughput.png), shown in docs/safety.md.

    python tools/bench_safety.py [--seeds 0-19] [--jobs 2]
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from hair.cli import main

DOCS = Path(__file__).resolve().parents[1] / "docs"

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0-19")
    parser.add_argument("--jobs", default=str(os.cpu_count() or 1))
    args = parser.parse_args()
    sys.exit(main(["bench", "safety", "--seeds", args.seeds, "--jobs", args.jobs, "--out", str(DOCS)]))
