"""Calibration on real people: every estimator calibrated the same way on 30 reaches of a source and scored
on the rest, and hair calibrated k-fold against its default, on each real source of ../shared/data.

    python tools/bench_real.py --import-only         # once: the Vicon recordings as runs/real/ sessions
    python tools/bench_calibration.py [--sessions runs/real] [--size 30] [--trials 60]

Writes docs/calibration.json and prints the table of docs/calibration.md. Each source: the real sessions
at 20 Hz, whole (every labelled reach in its session) and as trials (each reach that sets off away from
the goals on its own), with the head as gaze and without.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hair.bench.calibrate import CalibrationSpec, calibrate, calibrated_rows
from hair.bench.quality import ESTIMATORS, summarise
from hair.bench.sessions import load_sessions, starts_away, trials

PEERS = ("cost_inference", "angle_filter", "angle_filter_gaze", "nearest_goal")
SOURCES = {f"real {how} 20 Hz {gaze}": (f"*-20-{gaze}", how) for gaze in ("nogaze", "gaze") for how in ("sessions", "trials")}


def source_reaches(root: Path, pattern: str, how: str) -> list:
    reaches = load_sessions(sorted(root.glob(pattern)))
    return reaches if how == "sessions" else trials(starts_away(reaches))


def figures(summary: list[dict]) -> dict[str, list[float]]:
    return {r["estimator"]: [round(r["final_accuracy"], 3), round(r["median_lock_fraction"], 3),
                             round(r["wrong_commits"], 3)] for r in summary}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sessions", default=str(ROOT / "runs" / "real"), help="tools/bench_real.py's sessions")
    parser.add_argument("--size", type=int, default=30, help="reaches each estimator is calibrated on (default 30)")
    parser.add_argument("--trials", type=int, default=60, help="Optuna trials per fit (default 60)")
    parser.add_argument("-o", "--out", default=str(ROOT / "docs" / "calibration.json"))
    args = parser.parse_args()
    root = Path(args.sessions)
    if not any(root.glob("*-20-*")):
        raise SystemExit(f"no real sessions under {root}: run python tools/bench_real.py --import-only first")
    spec = CalibrationSpec(trials=args.trials)
    entries = [ESTIMATORS["hair"], *(ESTIMATORS[p] for p in PEERS)]
    out: dict = {"size": args.size, "trials": args.trials, "sources": {}}
    for name, (pattern, how) in SOURCES.items():
        t0 = time.perf_counter()
        reaches = source_reaches(root, pattern, how)
        same_way = figures(summarise(calibrated_rows(entries, reaches, args.size, spec)))
        kfold = calibrate(spec, reaches, say=lambda line: None)
        out["sources"][name] = {"reaches": len(reaches), "calibrated_same_way": same_way,
                                "hair_kfold": {k: [round(v[m], 3) for m in ("final_accuracy", "median_lock_fraction",
                                                                           "wrong_commits")]
                                               for k, v in kfold.held_out.items()}}
        print(f"{name}: {len(reaches)} reaches, {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
    Path(args.out).write_text(json.dumps(out, indent=1) + "\n")
    print(table(out))
    return 0


def table(data: dict) -> str:
    """The markdown table of docs/calibration.md: final / median lock / wrong per estimator and source."""
    sources = list(data["sources"])
    lines = ["| estimator | " + " | ".join(f"{s} ({data['sources'][s]['reaches']})" for s in sources) + " |",
             "| --- |" + " --- |" * len(sources)]
    names = list(next(iter(data["sources"].values()))["calibrated_same_way"])
    for name in names:
        cells = ["{:.2f} / {:.2f} / {:.2f}".format(*data["sources"][s]["calibrated_same_way"][name]) for s in sources]
        lines.append(f"| {name}, calibrated on {data['size']} | " + " | ".join(cells) + " |")
    for which in ("default", "calibrated"):
        cells = ["{:.2f} / {:.2f} / {:.2f}".format(*data["sources"][s]["hair_kfold"][which]) for s in sources]
        lines.append(f"| hair {which}, 3-fold | " + " | ".join(cells) + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
