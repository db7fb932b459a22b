"""What recording costs (issue 5): the wall time of paper_test3 with no recording, with a recording
without HMD images, and with images at 10 Hz, in one run of this tool (alternating, median of N). The
added share is paired: each round's recording against that round's run without, so a machine that
slows down or speeds up between rounds (a shared VM) moves both; its median and range over the rounds
are printed.

    python tools/bench_recording.py [--scenario paper_test3] [--runs 9]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
from pathlib import Path

from hair.record import RecordConfig
from hair.runner import run_scenario
from hair.scenario import load_scenario


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenario", default="paper_test3")
    parser.add_argument("--runs", type=int, default=9)
    args = parser.parse_args()
    sc = load_scenario(args.scenario)
    tmp = Path(tempfile.mkdtemp())
    modes = {
        "no recording": dict(record=False),
        "recording, images off": dict(record=tmp / "a.rrd", record_config=RecordConfig(images_hz=0)),
        "recording, images 10 Hz (320x180)": dict(record=tmp / "b.rrd", record_config=RecordConfig(images_hz=10)),
    }
    walls: dict[str, list[float]] = {m: [] for m in modes}
    sim = 0.0
    for _ in range(args.runs):
        for mode, kwargs in modes.items():
            s = run_scenario(sc, seed=0, **kwargs).summary
            walls[mode].append(s["wall_time_s"])
            sim = s["sim_time_s"]
    base = walls["no recording"]
    print(f"{args.scenario}: {sim:.2f} s simulated; median of {args.runs} alternating runs\n")
    print("| mode | wall time | real-time factor | added wall time (median, range over the rounds) |\n"
          "| --- | --- | --- | --- |")
    for mode, w in walls.items():
        m = statistics.median(w)
        shares = [100 * (a - b) / b for a, b in zip(w, base)]
        print(f"| {mode} | {m * 1e3:.0f} ms | {sim / m:.1f}x | {statistics.median(shares):+.0f}% "
              f"({min(shares):+.0f}% to {max(shares):+.0f}%) |")
    size = {p.name: p.stat().st_size for p in tmp.glob("*.rrd")}
    print(f"\nrecording sizes: images off {size.get('a.rrd', 0) / 1e6:.1f} MB, images on {size.get('b.rrd', 0) / 1e6:.1f} MB")


if __name__ == "__main__":
    main()
