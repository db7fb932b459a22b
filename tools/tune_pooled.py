"""Tune the ``hair`` preset on tuning data pooled over sources: the reach suite's tuning half with the
measured human, and the tuning recordings of the real sessions (tools/bench_real.py's split), each as
whole sessions and with every reach cut out as its own trial (:func:`hair.bench.sessions.trials`), of
the reaches that set off away from every goal (:func:`hair.bench.sessions.starts_away`).

A coordinate search from the current preset: each parameter in turn is multiplied by the factors of
``--steps`` and kept where the objective (the mean over the sources of final accuracy - median lock
fraction - w x wrong commits, w = --wrong-weight) rises. The held-out halves never inform it.

    python tools/bench_real.py   # imports the recordings into runs/real (once)
    python tools/tune_pooled.py [--passes 2] [--params kappa,min_step,...]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np

from hair.bench.quality import ESTIMATORS, Entry, evaluate, score, summarise
from hair.bench.reaches import make_suite
from hair.bench.sessions import load_sessions, starts_away, trials
from hair.errors import HairError
from hair.estimation.presets import PRESETS

sys.path.insert(0, str(ROOT / "tools"))
from bench_real import split  # the fixed split by recording

PARAMS = ("kappa", "unknown_margin", "kappa_near", "near_m", "near_ratio", "min_step", "dwell", "commit_no_gaze",
          "commit", "hand_tau", "alpha", "beta", "unknown_floor", "kappa_dir", "dir_window", "dir_min_m")


def sources(real: Path, n: int) -> dict[str, list]:
    """The tuning data by source: the suite's tuning half (measured human; its hand-only reaches with goals
    15 cm or more apart on their own too, the form of the table-top studies), the ideal suite's (so the
    simulator's scripted worker keeps working), the real tuning sessions and their trials."""
    sessions = starts_away(load_sessions(split(real)["tune"]))
    suite = make_suite(n, 0, "tune")
    return {"suite": suite, "suite, hand only, 15+ cm": [r for r in suite if not r.condition.gaze
                                                           and r.condition.spacing >= 0.15],
            "ideal suite": make_suite(n, 0, "tune", human="ideal"),
            "real sessions": sessions, "real trials": trials(sessions)}


def objective(params: dict, data: dict[str, list], wrong_weight: float, jobs: int,
              peer: str | None = None) -> tuple[float, dict]:
    """The mean over the sources of final accuracy - median lock - w x wrong commits, for ``hair`` with
    ``params`` changed, or for the peer ``peer`` with these parameters at its best threshold per source."""
    entry = (Entry("hair", preset="hair", params=params) if peer is None
             else Entry(peer, peer=ESTIMATORS[peer].peer, params={**ESTIMATORS[peer].params, **params}))
    out = {}
    for name, reaches in data.items():
        rows = summarise(evaluate(reaches, [entry], jobs=jobs))
        row = max(rows, key=lambda r: score(r, wrong_weight))
        out[name] = (row["final_accuracy"], row["median_lock_fraction"], row["wrong_commits"])
    total = sum(score({"final_accuracy": a, "median_lock_fraction": lk, "wrong_commits": w}, wrong_weight)
                for a, lk, w in out.values()) / len(out)
    return total, out


def _current(base, peer: str | None, name: str) -> float:
    return getattr(base, name) if peer is None else ESTIMATORS[peer].params[name]


def _fmt(parts: dict) -> str:
    return "; ".join(f"{k} {a:.3f}/{lk:.2f}/{w:.3f}" for k, (a, lk, w) in parts.items())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--real", default=str(ROOT / "runs" / "real"))
    parser.add_argument("--n", type=int, default=1200)
    parser.add_argument("--passes", type=int, default=2)
    parser.add_argument("--params", default=",".join(PARAMS))
    parser.add_argument("--steps", default="0.5,0.7,1.4,2.0")
    parser.add_argument("--wrong-weight", type=float, default=3.0)
    parser.add_argument("--start", nargs="*", default=[], metavar="K=V")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--random", type=int, default=0, help="random draws before the coordinate passes")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--peer", choices=[k for k, e in ESTIMATORS.items() if e.peer], default=None,
                        help="tune this peer's parameters instead of hair's (from its current ones)")
    args = parser.parse_args()
    data = sources(Path(args.real), args.n)
    base = PRESETS["hair"] if args.peer is None else None
    if args.peer is not None and args.params == ",".join(PARAMS):
        args.params = ",".join(ESTIMATORS[args.peer].params)
    params = {k: float(v) for k, v in (kv.split("=", 1) for kv in args.start)}
    best, parts = objective(params, data, args.wrong_weight, args.jobs, args.peer)
    print(f"start {best:.4f} {_fmt(parts)}", flush=True)
    rng = np.random.default_rng(args.seed)
    for k in range(args.random):  # log-uniform draws around the best so far, each parameter by up to 2x
        trial = dict(params)
        for name in args.params.split(","):
            current = trial.get(name, _current(base, args.peer, name))
            value = round(current * float(np.exp(rng.uniform(-0.7, 0.7))), 4)
            if name in ("commit", "commit_no_gaze", "near_ratio"):
                value = min(value, 0.99)
            trial[name] = value
        try:
            got, got_parts = objective(trial, data, args.wrong_weight, args.jobs, args.peer)
        except HairError as exc:
            print(f"  draw {k}: {exc}")
            continue
        print(f"draw {k}: {got:.4f} {_fmt(got_parts)}", flush=True)
        if got > best + 1e-4:
            best, parts, params = got, got_parts, trial
            print(f"  best {params}", flush=True)
    steps = [float(s) for s in args.steps.split(",")]
    for p in range(args.passes):
        for name in args.params.split(","):
            current = params.get(name, _current(base, args.peer, name))
            for f in steps:
                value = round(current * f, 4)
                if name in ("commit", "commit_no_gaze", "near_ratio", "switch") and not 0 < value <= 0.999:
                    continue
                trial = {**params, name: value}
                try:
                    got, got_parts = objective(trial, data, args.wrong_weight, args.jobs, args.peer)
                except HairError as exc:  # an invalid combination
                    print(f"  {name}={value}: {exc}")
                    continue
                if got > best + 1e-4:
                    best, parts, params = got, got_parts, trial
                    print(f"pass {p} {name}={value}: {best:.4f} {_fmt(parts)}", flush=True)
    print("best", params)


if __name__ == "__main__":
    main()
