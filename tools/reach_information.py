"""How early does a hand's motion name its goal at all? A ceiling for any hand-only estimator.

For every reach, at 10%, 20%, ... 100% of its samples (from setting off to arrival), each simple cue
picks one goal from what has been seen up to then:

- ``nearest``: the goal nearest the hand;
- ``direction``: the goal best aligned with the hand's velocity (over the last 0.1 s);
- ``ahead 0.2 s`` / ``ahead 0.4 s``: the goal nearest the hand extrapolated that far at its velocity;
- ``from start``: the goal best aligned with the hand's displacement since it set off.

The share of reaches in which a cue picks the true goal is an upper bound for committing that early
with few wrong commits: an estimator that names a goal at 40% of the reach is wrong on at least about
1 - (the best cue's share) of the reaches it names, unless it finds a cue better than these.

    python tools/bench_real.py              # imports the recordings into runs/real (once)
    python tools/reach_information.py       # writes docs/reach_information.csv, prints the table
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tools"))

from bench_real import split  # the fixed split by recording

from hair.bench.reaches import Reach, make_suite
from hair.bench.sessions import load_sessions, starts_away, trials

FRACTIONS = tuple(round(0.1 * k, 1) for k in range(1, 11))
CUES = ("nearest", "direction", "ahead 0.2 s", "ahead 0.4 s", "from start")
VELOCITY_S = 0.1


def _hand_path(reach: Reach) -> tuple[np.ndarray, np.ndarray] | None:
    """Times and hand points of a reach's trace (either hand; tracking gaps interpolated), or None."""
    t = np.array([o.t for o in reach.observations])
    p = np.array([o.hand if o.hand is not None else o.left_hand if o.left_hand is not None else (np.nan,) * 3
                  for o in reach.observations], dtype=float)
    ok = ~np.isnan(p[:, 0])
    if ok.sum() < 5:
        return None
    return t, np.column_stack([np.interp(t, t[ok], p[ok, c]) for c in range(3)])


def picks(reach: Reach) -> dict[str, list[bool]] | None:
    """For each cue, whether it picks the true goal at each of :data:`FRACTIONS` of the reach."""
    path = _hand_path(reach)
    end = len(reach.observations) if reach.end is None else reach.end
    if path is None or end - reach.start < 5:
        return None
    t, p = path
    goals = np.array([g.position for g in reach.goals], dtype=float)
    truth = [g.id for g in reach.goals].index(reach.truth)

    def nearest(q: np.ndarray) -> int:
        return int(np.argmin(np.linalg.norm(goals - q, axis=1)))

    def aligned(origin: np.ndarray, direction: np.ndarray) -> int:
        to = goals - origin
        return int(np.argmax(to @ direction / (np.linalg.norm(to, axis=1) * np.linalg.norm(direction) + 1e-12)))

    out: dict[str, list[bool]] = {c: [] for c in CUES}
    for f in FRACTIONS:
        k = reach.start + round(f * (end - 1 - reach.start))
        j = int(np.searchsorted(t, t[k] - VELOCITY_S))
        v = (p[k] - p[j]) / max(t[k] - t[j], 1e-6)
        got = {"nearest": nearest(p[k]), "direction": aligned(p[k], v), "ahead 0.2 s": nearest(p[k] + 0.2 * v),
               "ahead 0.4 s": nearest(p[k] + 0.4 * v), "from start": aligned(p[reach.start], p[k] - p[reach.start])}
        for cue, g in got.items():
            out[cue].append(g == truth)
    return out


def table(reaches: list[Reach]) -> tuple[int, dict[str, list[float]]]:
    """The number of reaches scored and each cue's share of right picks at each fraction."""
    rows = [r for r in map(picks, reaches) if r is not None]
    return len(rows), {c: [float(np.mean([r[c][i] for r in rows])) for i in range(len(FRACTIONS))] for c in CUES}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--real", default=str(ROOT / "runs" / "real"))
    parser.add_argument("--out", default=str(ROOT / "docs" / "reach_information.csv"))
    args = parser.parse_args()
    folders = [p for part in split(Path(args.real)).values() for p in part if p.parent.name.endswith("nogaze")]
    suite = [r for r in make_suite(1200, 0) if not r.condition.gaze]
    sources = {"real trials, hand only": trials(starts_away(load_sessions(folders))),
               "suite (measured worker), hand only": suite}
    out = []
    for name, reaches in sources.items():
        n, shares = table(reaches)
        print(f"\n{name} ({n} reaches): share of reaches where the cue picks the true goal, by fraction of the reach")
        print(f"  {'cue':<12} " + " ".join(f"{f:>5.1f}" for f in FRACTIONS))
        for cue, vals in shares.items():
            print(f"  {cue:<12} " + " ".join(f"{v:5.2f}" for v in vals))
            out.append({"source": name, "reaches": n, "cue": cue, **{f"{f:.1f}": round(v, 3) for f, v in zip(FRACTIONS, vals)}})
    with open(args.out, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(out[0]))
        writer.writeheader()
        writer.writerows(out)
    print(f"\nwrote {args.out}")


if __name__ == "__main__":
    main()
