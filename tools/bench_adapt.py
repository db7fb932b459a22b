"""Online adaptation on real people: each real source's sessions played one after another as one continuous
session, the default preset against the estimator that re-tunes itself while it runs
(hair.bench.adapt.AdaptiveEstimator), scored on the reaches after the first ``--after``.

    python tools/bench_real.py --import-only     # once: the Vicon recordings as runs/real/ sessions
    python tools/bench_adapt.py [--after 10] [--every 5] [--trials 30]

The reaches are scored against the sessions' own labels (reaches.csv), from the onset, as
`hair estimate --reaches` scores them; the adaptive estimator sees no label, only the samples. Writes
docs/adapt.json; docs/calibration.md shows it.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hair.bench.adapt import AdaptiveEstimator, AdaptOptions
from hair.bench.calibrate import CalibrationSpec
from hair.estimation import GoalEstimator
from hair.estimation.metrics import score_reaches
from hair.formats.trace import LabelledReach, read_goals, read_reaches, read_trace

GAP_S = 5.0


def continuous(source: Path):
    """A source's sessions one after another (each shifted to start GAP_S after the last), its goals and
    labelled reaches."""
    obs, reaches, offset = [], [], 0.0
    folders = sorted(p for p in source.iterdir() if (p / "trace.csv").exists())
    for folder in folders:
        trace = read_trace(folder / "trace.csv")
        shift = offset - trace[0].t
        obs += [dataclasses.replace(o, t=o.t + shift) for o in trace]
        reaches += [LabelledReach(r.t_start + shift, r.t_end + shift, r.goal) for r in read_reaches(folder / "reaches.csv")]
        offset = obs[-1].t + GAP_S
    return obs, read_goals(folders[0] / "goals.json"), reaches


def figures(rows: list[dict]) -> list[float]:
    if not rows:
        return [float("nan")] * 3
    return [round(statistics.fmean(r["final_estimate"] == r["goal"] for r in rows), 3),
            round(statistics.median(r["lock_fraction"] for r in rows), 3),
            round(statistics.fmean(r["wrong_commit"] for r in rows), 3)]


def timing(source: Path, options: AdaptOptions) -> dict[str, list[float]]:
    """``update``'s cost per sample [us] (mean, median, max) on one source's continuous session: the preset,
    adapting in the sample, adapting in a worker thread."""
    obs, goals, _ = continuous(source)
    out = {}
    for name, make in (("GoalEstimator", lambda: GoalEstimator(goals, "hair")),
                       ("adapting in the sample", lambda: AdaptiveEstimator(goals, "hair", options=options)),
                       ("adapting in a worker", lambda: AdaptiveEstimator(goals, "hair", options=options, background=True))):
        est, ts = make(), []
        for o in obs:
            t0 = time.perf_counter()
            est.update(o)
            ts.append(time.perf_counter() - t0)
        us = np.array(ts) * 1e6
        out[name] = [round(float(us.mean()), 1), round(float(np.median(us)), 1), round(float(us.max()), 1)]
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sessions", default=str(ROOT / "runs" / "real"))
    parser.add_argument("--after", type=int, default=10, help="completed reaches before the first tuning; the "
                                                              "reaches after them are scored (default 10)")
    parser.add_argument("--every", type=int, default=5, help="new reaches between tunings (default 5)")
    parser.add_argument("--trials", type=int, default=30, help="trials per tuning (default 30)")
    parser.add_argument("-o", "--out", default=str(ROOT / "docs" / "adapt.json"))
    parser.add_argument("--timing", default="HumanRobotHandover-left-20-nogaze",
                        help="the source whose continuous session times update (default the longest)")
    args = parser.parse_args()
    sources = sorted(p for p in Path(args.sessions).glob("*-20-*") if p.is_dir())
    if not sources:
        raise SystemExit(f"no real sessions under {args.sessions}: run python tools/bench_real.py --import-only first")
    options = AdaptOptions(min_reaches=args.after, every=args.every, spec=CalibrationSpec(trials=args.trials))
    out, pooled = {"after": args.after, "every": args.every, "trials": args.trials, "sources": {}}, {"preset": [], "adaptive": []}
    for source in sources:
        t0 = time.perf_counter()
        obs, goals, labelled = continuous(source)
        later = labelled[args.after:]
        points = np.array([g.position for g in goals])
        hands = [o.hand for o in obs]
        preset = GoalEstimator(goals, "hair").run(obs)
        adaptive = AdaptiveEstimator(goals, "hair", options=options)
        adapted = adaptive.run(obs)
        row = {"reaches": len(labelled), "scored": len(later), "changes": [round(c.t, 2) for c in adaptive.changes]}
        for name, estimates in (("preset", preset), ("adaptive", adapted)):
            scored = score_reaches([e.t for e in estimates], [e.state for e in estimates], later, hands, points)
            pooled[name] += scored
            row[name] = figures(scored)
        out["sources"][source.name] = row
        print(f"{source.name}: {len(labelled)} reaches, {len(adaptive.changes)} change(s), preset {row['preset']}, "
              f"adaptive {row['adaptive']} ({time.perf_counter() - t0:.0f} s)", file=sys.stderr, flush=True)
    out["pooled"] = {name: figures(rows) for name, rows in pooled.items()}
    out["pooled"]["scored"] = len(pooled["preset"])
    out["update_us"] = {"source": args.timing, **timing(Path(args.sessions) / args.timing,
                                                         dataclasses.replace(options, min_reaches=10))}
    Path(args.out).write_text(json.dumps(out, indent=1) + "\n")
    print(json.dumps(out["pooled"]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
