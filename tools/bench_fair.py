"""The ``hair`` preset before and after issue 30, beside the peers, on fair reaches (scored from their
onset) and on the labelled ones, by source: the real recordings (tools/bench_real.py's import in
runs/real; sessions whole and as trials, hand only at 20 and 30 Hz, and with the head), the measured
and the ideal suite, a table-top proxy of trial-based studies (six goals 15 or 25 cm apart, 20 Hz,
0.5-1 cm tracking noise, no gaze, reaches from a rest position; seed 11 tunes, seed 12 is held out), and a
ring proxy of the hidden reaches of issue 30 (:func:`ring_proxy`; seed 5 tunes, 6 is held out).

    python tools/bench_real.py            # once: imports the recordings into runs/real
    python tools/bench_fair.py [--part held-out|tune]
    python tools/bench_fair.py --part tune --score '{}' '{"commit_no_gaze": 0.6}'   # the tuning objective

Writes docs/fair_reaches_<part>.csv and prints the table of docs/real_motion.md ("Fair reaches").
``--score`` prints instead, for ``hair`` with each JSON object of parameter overrides, the objective the
presets of issue 30 were chosen by (final accuracy - median lock - 1.5 wrong commits, from the onset,
averaged over :data:`OBJECTIVE`) and each source's figures, with the calibrated ring beside them (not in
the objective): the "objective" figures of docs/real_motion.md.
"""

from __future__ import annotations

import argparse
import csv
import json
import statistics
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tools"))

import bench_real

from hair.bench.onset import onset_index
from hair.bench.quality import ESTIMATORS, Entry
from hair.bench.reaches import Condition, Reach, make_reach, make_suite
from hair.bench.sessions import load_sessions, starts_away, trials
from hair.estimation.batch import run_batch
from hair.estimation.metrics import lock_fraction, wrong_commit
from hair.types import Goal, Observation

BEFORE = {"kappa_dir": 0.0, "commit_no_gaze": 0.8216, "kappa_origin": 0.0}
"""The ``hair`` preset before issue 30 (what it changed)."""
BEFORE_ORIGIN = {"commit_no_gaze": 0.7, "kappa_origin": 0.0}
"""The ``hair`` preset before the evidence from where the reach started (2026-12-23)."""
OBJECTIVE = ("real sessions 20 Hz nogaze", "real trials 20 Hz nogaze", "real trials 30 Hz gaze", "suite measured",
             "suite ideal", "ring proxy", "wide ring", "curved ring", "short ring")
"""The nine sources the tuning objective averages over (``--score``)."""
CALIBRATED = {"bow": 0.0, "lift": 0.15, "short": 0.045}
"""The ring that reproduces the hidden set's figures best (tools/bench_rings.py --calibrate)."""


def proxy(seed: int, n: int = 300) -> list:
    rng = np.random.default_rng(seed)
    return [make_reach(Condition("table", 6, (0.15, 0.25)[k % 2], 20, (0.005, 0.01)[(k // 2) % 2], False, 1.0,
                                 bool(rng.random() < 0.25), False), rng) for k in range(n)]


HAIR = ("hair", Entry("hair", preset="hair"), None)
HAIR_BEFORE_30 = ("hair before issue 30", Entry("before", preset="hair", params=BEFORE), None)
PEERS = [(f"{p}@{t:g}", ESTIMATORS[p], t) for p in ("cost_inference", "angle_filter", "nearest_goal") for t in (0.5, 0.7, 0.9)]
"""The rows every table of issue 30 scores: (name, estimator, commitment threshold or None)."""


def ring_proxy(seed: int, n: int = 300, bias: float = 0.02, spread: float = 0.03, bow: float = 0.03,
               noise: float = 0.005, span: float = 150.0, lift: float = 0.0, rows: bool = False,
               short: float = 0.0) -> list:
    """Reaches like the hidden set of issue 30 (one person's wrist from a rest point to one of six table
    objects, 20 Hz, hand only): six goals on an arc of 0.4 m about the rest point over 150 degrees, the
    person's own end points ``bias`` (per goal, 2 cm) and ``spread`` (per reach, 3 cm) off the goals,
    ``noise`` (5 mm) tracking noise, a ``bow`` (3 cm) sideways. Its layout was chosen so that the peers
    score near their hidden figures (nearest goal and cost inference commit no more wrongly than
    0.03-0.06, and all lock at 0.45-0.6). The *wide* ring (end points 5 and 4 cm off) reproduces the hidden
    set's final accuracy for `hair`; the *curved* ring (an 8 cm bow, 1 cm noise) is the hard case. Variants
    (tools/bench_rings.py): the goals over ``span`` degrees, a hand that ``lift``s first (its progress across
    the table starts that share of the reach late, rising 0.3 x ``lift`` m more), ``rows`` (every other goal
    at 0.7 of the radius), a wrist that stops ``short`` of the object (its end point that many metres nearer
    the rest point, as a wrist ends behind the fingers that grasp)."""
    rng = np.random.default_rng(seed)
    rest = np.array([0.2, -0.35, 0.8])
    angles = np.radians(np.linspace(-span / 2, span / 2, 6) + 60.0)
    radii = [0.4 * (0.7 if rows and k % 2 else 1.0) for k in range(6)]
    goals = tuple(Goal(f"g{k}", tuple(rest + r * np.array([np.cos(a), np.sin(a), 0.0])))
                  for k, (a, r) in enumerate(zip(angles, radii)))
    offsets = [rng.normal(0.0, bias, 3) * [1, 1, 0.3] for _ in goals]
    out = []
    for _ in range(n):
        k = int(rng.integers(len(goals)))
        end = np.array(goals[k].position) + offsets[k] + rng.normal(0.0, spread, 3) * [1, 1, 0.3]
        if short:
            away = np.array(goals[k].position) - rest
            end = end - short * away / np.linalg.norm(away)
        start_at = rest + rng.normal(0.0, 0.03, 3) * [1, 1, 0.2]
        duration = rng.uniform(0.7, 1.4)
        t = np.arange(0.0, 0.4 + duration + 0.3, 0.05)
        raw = np.clip((t - 0.4) / duration, 0.0, 1.0)
        s = raw**3 * (10 + raw * (-15 + 6 * raw))
        side = np.cross([0.0, 0.0, 1.0], end - start_at)
        sideways, up = rng.normal(0.0, bow) * side / np.linalg.norm(side), rng.uniform(0.0, 0.08)
        if lift == 0.0:
            arc = (4 * s * (1 - s))[:, None] * (sideways + [0.0, 0.0, up])
            hand = start_at + s[:, None] * (end - start_at) + arc
        else:  # across the table late, up at once
            h = np.clip((raw - lift) / (1.0 - lift), 0.0, 1.0)
            h = h**3 * (10 + h * (-15 + 6 * h))
            hand = (start_at + h[:, None] * (end - start_at) * [1, 1, 0] + s[:, None] * (end - start_at) * [0, 0, 1]
                    + (4 * h * (1 - h))[:, None] * sideways + (4 * s * (1 - s))[:, None] * [0.0, 0.0, up + 0.3 * lift])
        hand = hand + rng.normal(0.0, noise, (t.size, 3))
        cond = Condition("ring", 6, 0.2, 20, noise, False, round(duration, 3), True, False)
        first, last = int(np.searchsorted(t, 0.4 - 1e-9)), int(np.searchsorted(t, 0.4 + duration - 1e-9)) + 1
        out.append(Reach(cond, goals, goals[k].id, tuple(Observation(float(t[j]), hand[j]) for j in range(t.size)),
                         first, min(last, t.size)))
    return out


def sources(part: str) -> dict[str, list]:
    folders = bench_real.split(ROOT / "runs" / "real")[part]
    out = {}
    for rate in ("20", "30"):
        for gaze in ("nogaze", "gaze"):
            reaches = load_sessions([f for f in folders if f.parent.name.endswith(f"-{rate}-{gaze}")])
            out[f"real sessions {rate} Hz {gaze}"] = reaches
            out[f"real trials {rate} Hz {gaze}"] = trials(starts_away(reaches))
    out["suite measured"] = make_suite(1200, 0, part)
    out["suite ideal"] = make_suite(1200, 0, part, human="ideal")
    out["table-top proxy"] = proxy(11 if part == "tune" else 12)
    seed = 5 if part == "tune" else 6
    out["ring proxy"] = ring_proxy(seed)
    out["wide ring"] = ring_proxy(seed, bias=0.05, spread=0.04)
    out["curved ring"] = ring_proxy(seed, bow=0.08, noise=0.01)
    return out


def timelines(reaches: list, entry: Entry, thr: float | None) -> dict[int, list[str]]:
    unique = {id(r.observations): r for r in reaches}
    if entry.preset is not None:
        results = run_batch([(r.goals, r.observations) for r in unique.values()], entry.preset, **entry.params)
        return {k: res.state_names for k, res in zip(unique, results)}
    return {k: entry.timeline(r.goals, r.observations, (thr,))[thr] for k, r in unique.items()}


def measures(reaches: list, states: dict[int, list[str]], fair: bool) -> tuple[float, float, float]:
    rows = []
    for r in reaches:
        seq = states[id(r.observations)][(onset_index(r) if fair else r.start):r.end]
        rows.append((seq[-1] == r.truth, lock_fraction(seq, r.truth), wrong_commit(seq, r.truth)))
    return (float(np.mean([a for a, _, _ in rows])), statistics.median(b for _, b, _ in rows),
            float(np.mean([c for _, _, c in rows])))


def score_variants(part: str, variants: list[dict]) -> None:
    """Print the tuning objective of ``hair`` with each of ``variants`` (parameter overrides) on ``part``."""
    seed = 5 if part == "tune" else 6
    data = {k: v for k, v in sources(part).items() if k in OBJECTIVE}
    data["short ring"] = ring_proxy(seed, short=0.06)
    data["calibrated ring"] = ring_proxy(seed, **CALIBRATED)
    for params in variants:
        got = {k: measures(r, timelines(r, Entry("hair", preset="hair", params=params), None), True)
               for k, r in data.items()}
        objective = float(np.mean([f - lock - 1.5 * w for k, (f, lock, w) in got.items() if k in OBJECTIVE]))
        print(f"{json.dumps(params)}  objective {objective:.3f}")
        print("   " + " | ".join(f"{k}: {f:.2f} / {lock:.2f} / {w:.2f}" for k, (f, lock, w) in got.items()), flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--part", default="held-out", choices=("held-out", "tune"))
    parser.add_argument("--score", nargs="+", metavar="JSON", help="hair's parameter overrides to score")
    args = parser.parse_args()
    if args.score:
        return score_variants(args.part, [json.loads(a) for a in args.score])
    data = sources(args.part)
    estimators = [HAIR, ("hair before origin evidence", Entry("before origin", preset="hair", params=BEFORE_ORIGIN),
                         None), HAIR_BEFORE_30, *PEERS]
    table = []
    for name, entry, thr in estimators:
        for source, reaches in data.items():
            states = timelines(reaches, entry, thr)
            for fair in (True, False):
                f, lock, wrong = measures(reaches, states, fair)
                table.append({"estimator": name, "source": source, "reaches": len(reaches),
                              "scored": "from onset" if fair else "from labelled start",
                              "final_accuracy": round(f, 3), "median_lock_fraction": round(lock, 3),
                              "wrong_commits": round(wrong, 3)})
        print(name, file=sys.stderr)
    path = ROOT / "docs" / f"fair_reaches_{args.part}.csv"
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(table[0]))
        writer.writeheader()
        writer.writerows(table)
    shown = [s for s in data if "30 Hz" not in s]
    print("| estimator | " + " | ".join(f"{s} ({len(data[s])})" for s in shown) + " |")
    print("| --- |" + " --- |" * len(shown))
    for name, _, _ in estimators:
        cells = [next(r for r in table if (r["estimator"], r["source"], r["scored"]) == (name, s, "from onset"))
                 for s in shown]
        print(f"| {name} | " + " | ".join(f"{c['final_accuracy']:.2f} / {c['median_lock_fraction']:.2f} / "
                                         f"{c['wrong_commits']:.2f}" for c in cells) + " |")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
