"""Measure the human model on real people: the statistics of hair.bench.motion_stats over the imported
Vicon reaches (both hands, 30 Hz, with the head), written to docs/human_model.json, which the
``measured`` model of hair.human.model reads its distributions from.

    python tools/bench_real.py          # imports ../shared/data into runs/real (once)
    python tools/measure_human.py [--sessions 'runs/real/*-30-gaze']
"""

from __future__ import annotations

import argparse
import glob
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hair.bench.motion_stats import summarise_stats
from hair.bench.sessions import load_sessions


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sessions", default=str(ROOT / "runs" / "real" / "*-30-gaze"))
    parser.add_argument("-o", "--out", default=str(ROOT / "docs" / "human_model.json"))
    args = parser.parse_args()
    folders = sorted(glob.glob(args.sessions))
    if not folders:
        sys.exit(f"no sessions match {args.sessions} (run tools/bench_real.py first)")
    reaches = load_sessions(folders)
    stats = summarise_stats(reaches)
    out = {"source": "shared/data/human-robot-animations (Vicon, MIT), imported by tools/bench_real.py: "
                     f"{len(folders)} imports, {len(reaches)} labelled reaches, both hands, 30 Hz, head as HMD",
           "statistics": stats}
    Path(args.out).write_text(json.dumps(out, indent=1) + "\n")
    for key, entry in stats.items():
        print(f"{key:<20} {entry}")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
