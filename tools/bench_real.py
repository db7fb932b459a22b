"""The quality benchmark on real people: the Vicon recordings of ../shared/data imported as sessions,
split by recording into a tuning and a held-out part, scored beside the synthetic suite.

    python tools/bench_real.py [--data ../shared/data/human-robot-animations] [--out runs/real]

Import (once, into ``--out``): each task's recordings with one hand each (right, left), at 20 and 30 Hz,
with the head as the HMD and without (``--head ''``: the hand-only path that cells without gaze have).
Split (fixed): recordings 0, 2, 4, 6, advanced_0 and advanced_2 of each task tune, 1, 3, 5, 7 and
advanced_1 are held out. Sources: the real sessions whole; the same reaches as trials (each cut out on its own, of those
that set off 8 cm or more from every goal: the form of trial-based studies); the reach suite's held-out
half with the measured human and with the ideal one. Writes docs/real_quality.csv (every estimator at
every threshold, by source, split and gaze), prints the main tables, and draws docs/real_tradeoff.png
(held-out real sessions and trials, against the issue's target corner); ``--figures`` redraws it from the
CSV alone. Figures in docs/real_motion.md.
"""

from __future__ import annotations

import argparse
import csv
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hair.bench.quality import ESTIMATORS, evaluate, summarise
from hair.bench.quality_plots import plot_tradeoff
from hair.bench.reaches import make_suite
from hair.bench.sessions import load_sessions, starts_away, trials
from hair.paths import RECORDINGS_SOURCE, recordings_dir

TASKS = ("CollaborativeStacking", "ObjectInspection", "HumanRobotHandover")
TUNE = {"0", "2", "4", "6", "advanced_0", "advanced_2"}


def import_all(data: Path, out: Path) -> None:
    """The real sessions under ``out``: task-hand-rate-gaze/recording."""
    hair = [sys.executable, "-m", "hair.cli"]
    for task in TASKS:
        files = sorted(str(p) for p in (data / task).glob("*.csv"))
        for hand, other in (("right", "--left="), ("left", "--right=")):
            for rate in ("20", "30"):
                for gaze, head in (("gaze", []), ("nogaze", ["--head="])):
                    target = out / f"{task}-{hand}-{rate}-{gaze}"
                    if target.exists():
                        continue
                    print(f"importing {target.name}", file=sys.stderr)
                    subprocess.run([*hair, "import", "vicon", *files, "-o", str(target), "--rate", rate, other, *head],
                                   check=True, stdout=subprocess.DEVNULL)


def split(out: Path) -> dict[str, list[Path]]:
    folders = sorted(p for p in out.glob("*/*") if (p / "trace.csv").exists())
    return {"tune": [p for p in folders if p.name in TUNE], "held-out": [p for p in folders if p.name not in TUNE]}


def figures(path: Path) -> None:
    """docs/real_tradeoff*.png from the table: each held-out real source, every estimator and threshold."""
    with open(path, newline="") as fh:
        table = [{k: (v if k in ("source", "split", "estimator", "group") else float(v)) for k, v in r.items()}
                 for r in csv.DictReader(fh)]
    for source, name in (("real", "sessions"), ("real trials", "trials")):
        rows = [r for r in table if (r["source"], r["split"]) == (source, "held-out")]
        out = plot_tradeoff(rows, ROOT / "docs" / f"real_tradeoff_{name}.png",
                            f"held-out real {name} (hand only and head as gaze), {int(rows[0]['reaches'])} reaches",
                            target=(0.35, 0.03))
        print(f"wrote {out}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", default=str(recordings_dir()),
                        help="the recordings (default $HAIR_RECORDINGS, else ../shared/data/human-robot-animations)")
    parser.add_argument("--out", default=str(ROOT / "runs" / "real"))
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--figures", action="store_true", help="only redraw the figures from docs/real_quality.csv")
    parser.add_argument("--import-only", action="store_true", help="only import the recordings into --out")
    args = parser.parse_args()
    if args.figures:
        figures(ROOT / "docs" / "real_quality.csv")
        return
    data, out = Path(args.data), Path(args.out)
    if not data.is_dir():
        url, commit, licence = RECORDINGS_SOURCE
        sys.exit(f"no recordings at {data}: git clone {url} && git -C human-robot-animations checkout {commit} "
                 f"({licence}), then --data human-robot-animations or HAIR_RECORDINGS=human-robot-animations")
    import_all(data, out)
    if args.import_only:
        return
    entries = list(ESTIMATORS.values())
    table = []
    parts = {}
    for part, folders in split(out).items():
        reaches = load_sessions(folders)
        parts[("real", part)] = reaches
        # The judge's form: each reach its own trial, setting off away from the goals.
        parts[("real trials", part)] = trials(starts_away(reaches))
    parts[("synthetic measured", "held-out")] = make_suite(1200, 0, "held-out")
    parts[("synthetic ideal", "held-out")] = make_suite(1200, 0, "held-out", human="ideal")
    for (source, part), reaches in parts.items():
        rows = evaluate(reaches, entries, progress=True, jobs=args.jobs)
        for by in (None, "gaze"):
            table += [{"source": source, "split": part, **r} for r in summarise(rows, by=by)]
    path = ROOT / "docs" / "real_quality.csv"
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(table[0]))
        writer.writeheader()
        writer.writerows({k: round(v, 4) if isinstance(v, float) else v for k, v in r.items()} for r in table)
    for src, part, group in (("real", "held-out", "no gaze"), ("real", "held-out", "gaze"),
                             ("real trials", "held-out", "no gaze"), ("real", "tune", "no gaze"),
                             ("synthetic measured", "held-out", "all"), ("synthetic ideal", "held-out", "all")):
        print(f"\n{src} {part}, {group}: estimator / reaches / final accuracy / median lock / wrong commits")
        for r in table:
            if (r["source"], r["split"], r["group"]) == (src, part, group):
                print(f"  {r['estimator']:<24} {r['reaches']:>4} {r['final_accuracy']:.3f} "
                      f"{r['median_lock_fraction']:.3f} {r['wrong_commits']:.3f}")
    print(f"\nwrote {path}")
    figures(path)


if __name__ == "__main__":
    main()
