"""Tune the ``hair`` preset and every peer on the tuning half of the reach suite (issue 6).

A seeded random search over each estimator's own parameters, scored on the tuning half only by
final accuracy - median lock fraction - w x wrong commits (w = --wrong-weight, 10 by default, the bench's
``WRONG_WEIGHT``; peers at their best threshold), optionally minus 10 x the shortfall against the issue's
targets (--shortfall). Prints the best parameters found; they are copied by hand into
hair/estimation/params.py (``hair``) and hair/bench/quality.py (the peers), so the held-out half never
informs them.

The current ``hair`` preset came from three coordinate searches on the tuning halves of suites 0-3
pooled: ``--coordinate 3 --shortfall --dominance --suite-seeds 0-3`` from the preset before (which
came from ``--only hair --around --shortfall --dominance --trials 80 --seed 11`` on suite 0), finding
the gaze cone, kappa and beta, then the same with ``--start transition_dt=0.0333``, finding the
transition time step, kappa and alpha; a random round around it (``--only hair --around --shortfall
--dominance --trials 80 --seed 21 --suite-seeds 0-3``) found none better; then ``--coordinate 2
--shortfall --dominance --mean-weight 1 --suite-seeds 0-3`` found a point equal on the three measures
and earlier on the mean lock, which was taken; last, ``--coordinate 3 --params commit_no_gaze --shortfall
--dominance --mean-weight 1 --suite-seeds 0-7`` moved the threshold for samples without gaze alone
(``--params`` restricts the coordinate search), on eight halves, which hold enough hand-only wrong
commits to weigh it. The peers came from ``--only peers --peer-trials 60 --seed 2 --suite-seeds 0-3``
(every estimator by the same score; the shortfall term is zero at the ``hair`` optimum).
``--dominance`` also penalises the distance behind the best peer on each measure (``--dominance-weight``
points per unit, 10 by default); ``--mean-weight`` charges the mean lock fraction too;
``--resampled-median`` scores the median lock fraction as its expectation over resampled suites (see
:func:`resampled_median`; tried, with ``--dominance-weight 1000 --suite-seeds 0-7``, and not taken: see
docs/quality.md). ``--gaze-tail N --suite-seeds 0-7`` draws the gaze parameters N times on the gaze reaches
alone and prints their wrong commits against the tail of their lock fractions (the preset without the
gaze gates, ``--start commit_fixation=none commit_heading=none``, was on that front; see docs/quality.md);
``--fixation-grid`` tries the heading gate's grid (:data:`FIXATION_GRID`) the same way, with the preset,
each gate off and both off for reference, which chose it (``--fixation-grid --suite-seeds 0-7``).
``--coordinate N`` moves one parameter at a time from the preset (``--start k=v`` changes it first); ``--suite-seeds`` pools the tuning halves of several suites, so a
difference of a wrong commit or two is not chance; ``--jobs`` spreads each evaluation over processes.

    python tools/tune_quality.py [--trials 150] [--seed 1] [--sessions DIR ...]

With ``--sessions``, the search runs on your own recorded sessions (see hair.bench.sessions) instead.
"""

from __future__ import annotations

import argparse
import itertools
import math
import os
from collections.abc import Sequence

import numpy as np

from hair.bench import quality
from hair.bench.quality import Entry, evaluate, summarise
from hair.bench.reaches import make_suites, parse_seeds
from hair.bench.sessions import load_sessions

WRONG_WEIGHT = quality.WRONG_WEIGHT
TARGETS = {"final_accuracy": 0.98, "median_lock_fraction": 0.30, "wrong_commits": 0.02}
SHORTFALL = False
JOBS = 1
"""Worker processes for every evaluation (--jobs)."""
FRONTIER: dict[str, float] = {}
"""With --dominance: the best value of each measure among the peers at their best thresholds."""


def shortfall(row: dict) -> float:
    """Total distance from the issue's targets (0 when all three are met)."""
    return (max(0.0, TARGETS["final_accuracy"] - row["final_accuracy"])
            + max(0.0, row["median_lock_fraction"] - TARGETS["median_lock_fraction"])
            + max(0.0, row["wrong_commits"] - TARGETS["wrong_commits"]))


def behind_frontier(row: dict) -> float:
    """Total distance behind the best peer on each measure (0 when ``row`` beats them all at once)."""
    return sum(max(0.0, sense * (FRONTIER[key] - row[key])) for key, sense in quality.MEASURES if key in FRONTIER)


MEAN_WEIGHT = 0.0
"""With --mean-weight: how many points one unit of the mean lock fraction costs (the median alone is set
by the gaze reaches and never sees how late the reaches without gaze lock)."""


DOMINANCE_WEIGHT = 10.0
"""With --dominance: how many points each unit behind the best peer costs (--dominance-weight)."""
RESAMPLED = False
"""With --resampled-median: the median lock fraction is replaced by its expectation over resampled suites."""


def resampled_median(values) -> float:
    """The expected median of ``values`` over bootstrap resamples of the reaches: the order statistics
    weighted by the (normal approximation of the) chance that the resampled median falls on each, a
    band of about +-sqrt(n) ranks around the middle. With half the reaches locking at once (gaze) and
    half late, the plain median sits on the border between the two, at a rank that moves with the share
    of gaze reaches in the suite; the expectation sees both sides of that border, as the held-out half
    (with its own share) will."""
    x = np.sort(np.asarray(list(values), dtype=float))
    n = x.size
    k = np.arange(n) + 0.5
    w = np.exp(-((k - n / 2) ** 2) / (n / 2))  # rank of the resampled median ~ N(n/2, n/4)
    return float(w @ x / w.sum())


def _summarise(rows) -> list[dict]:
    """summarise(), with --resampled-median's median lock fraction."""
    out = summarise(rows)
    if RESAMPLED:
        locks: dict[str, list[float]] = {}
        for r in rows:
            locks.setdefault(quality.label(r), []).append(r["lock_fraction"])
        for row in out:
            row["median_lock_fraction"] = resampled_median(locks[row["estimator"]])
    return out


def _score(row: dict) -> float:
    base = quality.score(row, WRONG_WEIGHT) - MEAN_WEIGHT * row["mean_lock_fraction"]
    if SHORTFALL:
        base -= 10.0 * shortfall(row)
    return base - DOMINANCE_WEIGHT * behind_frontier(row) if FRONTIER else base


def _frontier(reaches) -> dict[str, float]:
    """Each measure's best value among the default peers, each at its best threshold, on ``reaches``."""
    peers = [e for e in quality.ESTIMATORS.values() if e.peer is not None]
    best = quality.best_threshold(_summarise(evaluate(reaches, peers, jobs=JOBS))).values()
    return {key: (max if sense > 0 else min)(row[key] for row in best) for key, sense in quality.MEASURES}


def _log_uniform(rng, lo, hi):
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


def _hair_params(rng) -> dict:
    return {
        "validation": str(rng.choice(["sphere", "circle"])),
        "decoder": "forward",
        "emission": "likelihood",
        "beta_per_goal": True,
        "kappa": round(_log_uniform(rng, 2, 60), 3),
        "kappa_gaze": round(_log_uniform(rng, 5, 400), 3),
        "unknown_margin": round(float(rng.uniform(0.2, 5.0)), 3),
        "min_step": round(float(rng.uniform(0.005, 0.06)), 4),
        "alpha": round(_log_uniform(rng, 0.005, 0.3), 4),
        "beta": round(float(rng.uniform(0.05, 0.9)), 3),
        "commit": round(float(rng.uniform(0.5, 0.95)), 3),
        "m": int(rng.choice([3, 5, 10])),
        "gaze_updates": bool(rng.random() < 0.5),
        "kappa_near": round(float(rng.uniform(0.0, 4.0)), 3),
        "near_m": round(float(rng.uniform(0.02, 0.08)), 3),
        "unknown_floor": round(float(rng.uniform(2.0, 10.0)), 3),
        "dwell": round(_log_uniform(rng, 2, 100), 3),
        "hand_tau": round(float(rng.uniform(0.0, 0.15)), 3),
        "commit_no_gaze": round(float(rng.uniform(0.5, 0.97)), 3),
    }


def _near_or_off(rng, current: float, sigma: float, fresh, lo: float = 0.0, hi: float = math.inf) -> float:
    """0 in a third of the draws; else ``current`` scaled by exp(N(0, sigma)), or ``fresh()`` while it
    is 0; clipped to [lo, hi] and rounded."""
    if rng.random() < 1 / 3:
        return 0.0
    value = current * math.exp(rng.normal(0.0, sigma)) if current > 0 else fresh()
    return round(float(min(hi, max(lo, value))), 4)


def _around_hair(rng) -> dict:
    """A random neighbour of the current ``hair`` preset (multiplicative steps of about 30%)."""
    import dataclasses

    from hair.estimation.presets import HAIR

    base = dataclasses.asdict(HAIR)
    out = {k: base[k] for k in ("validation", "decoder", "emission", "beta_per_goal", "gaze_updates", "m")}
    for key, hi in (("kappa", 100), ("kappa_gaze", 1000), ("unknown_margin", 10), ("kappa_near", 10),
                    ("near_m", 0.1), ("min_step", 0.1), ("alpha", 0.5), ("unknown_floor", 20), ("dwell", 200),
                    ("hand_tau", 0.3)):
        out[key] = round(float(min(hi, base[key] * math.exp(rng.normal(0.0, 0.3)))), 4)
    out["beta"] = round(float(min(0.9, base["beta"] * math.exp(rng.normal(0.0, 0.3)))), 4)
    for key in ("commit", "commit_no_gaze"):
        start = base[key] if base[key] is not None else base["commit"]
        out[key] = round(float(min(0.97, max(0.5, start + rng.normal(0.0, 0.05)))), 3)
    # Each off in a third of the draws, else near its current value (drawn afresh when it is off).
    out["gaze_dt"] = _near_or_off(rng, base["gaze_dt"], 0.3, lambda: _log_uniform(rng, 1 / 90, 1 / 20), 1 / 90, 1 / 20)
    out["gaze_cone"] = _near_or_off(rng, base["gaze_cone"], 0.2, lambda: rng.uniform(0.06, 0.15), hi=0.3)
    out["transition_dt"] = _near_or_off(rng, base["transition_dt"], 0.2, lambda: _log_uniform(rng, 1 / 90, 1 / 20))
    return out


def _tau(rng) -> float:
    """A hand low-pass time constant: none in a third of the draws, else 10-150 ms."""
    return 0.0 if rng.random() < 1 / 3 else round(float(rng.uniform(0.01, 0.15)), 3)


PEER_SPACES = {
    "cost_inference": lambda rng: {"beta": round(_log_uniform(rng, 1, 200), 3), "hand_tau": _tau(rng)},
    "angle_filter": lambda rng: {"kappa": round(_log_uniform(rng, 0.1, 10), 3), "switch": round(_log_uniform(rng, 0.001, 0.2), 4),
                                 "min_speed": round(_log_uniform(rng, 0.01, 1.0), 3), "hand_tau": _tau(rng)},
    "angle_filter_gaze": lambda rng: {"kappa": round(_log_uniform(rng, 0.1, 10), 3), "switch": round(_log_uniform(rng, 0.001, 0.2), 4),
                                      "min_speed": round(_log_uniform(rng, 0.01, 1.0), 3), "kappa_gaze": round(_log_uniform(rng, 1, 400), 3),
                                      "hand_tau": _tau(rng)},
    "nearest_goal": lambda rng: {"tau": round(_log_uniform(rng, 0.005, 0.3), 4)},
    "gaze_only": lambda rng: {"kappa": round(_log_uniform(rng, 5, 2000), 3)},
}


def _search(name, make_entry, space, reaches, trials, rng):
    best = None
    for k in range(trials):
        params = space(rng)
        rows = evaluate(reaches, [make_entry(params)], jobs=JOBS)
        row = max(_summarise(rows), key=_score) if rows else None
        if best is None or _score(row) > _score(best[1]):
            best = (params, row)
            print(f"  {name} trial {k}: score {_score(row):.3f}  acc {row['final_accuracy']:.3f} lock "
                  f"{row['median_lock_fraction']:.3f} wrong {row['wrong_commits']:.3f}  {row['estimator']} {params}", flush=True)
    return best


COORDINATES = ("kappa", "kappa_gaze", "unknown_margin", "kappa_near", "near_m", "min_step", "alpha", "beta",
               "unknown_floor", "dwell", "hand_tau", "gaze_dt", "gaze_cone", "transition_dt", "commit", "commit_no_gaze")
FROM_OFF = {"gaze_cone": (0.06, 0.08, 0.1, 0.12), "transition_dt": (1 / 90, 1 / 60, 1 / 30, 1 / 20)}
"""--coordinate's candidates for a parameter while it is off (0 cannot be scaled)."""
"""The ``hair`` parameters --coordinate moves one at a time."""


def _coordinate(reaches, passes: int, start: dict | None = None, keys: Sequence[str] = COORDINATES
                ) -> tuple[dict, dict]:
    """Coordinate search from the current ``hair`` preset: each parameter in turn scaled by 0.7, 0.85,
    1.15 and 1.3 (commitment thresholds moved by -0.04 to +0.04), the others kept; a move is kept when it
    raises the score. The random search moves every parameter at once and rarely finds a single one's
    better value. ``keys``: the parameters moved (default: all of :data:`COORDINATES`)."""
    import dataclasses

    from hair.estimation.presets import HAIR

    params = start or dataclasses.asdict(HAIR)

    def run(p: dict) -> dict:
        return _summarise(evaluate(reaches, [Entry("hair", preset="paper", params=p)], jobs=JOBS))[0]

    best_row = run(params)
    print(f"  start: score {_score(best_row):.3f}", flush=True)
    for k in range(passes):
        moved = False
        for key in keys:
            if key.startswith("commit"):
                candidates = [round(min(0.99, max(0.5, params[key] + d)), 3) for d in (-0.04, -0.02, 0.02, 0.04)]
            elif params[key] == 0 and key in FROM_OFF:
                candidates = [round(v, 4) for v in FROM_OFF[key]]
            else:
                candidates = [round(params[key] * f, 4) for f in (0.7, 0.85, 1.15, 1.3)]
            for value in candidates:
                trial = {**params, key: value}
                try:
                    row = run(trial)
                except ValueError:  # e.g. a beta the transition cannot take
                    continue
                if _score(row) > _score(best_row) + 1e-9:
                    params, best_row, moved = trial, row, True
                    print(f"  pass {k}: {key} = {value}: score {_score(row):.3f}  acc {row['final_accuracy']:.3f} lock "
                          f"{row['median_lock_fraction']:.3f} wrong {row['wrong_commits']:.3f} mean "
                          f"{row['mean_lock_fraction']:.3f}", flush=True)
        if not moved:
            break
    return params, best_row


def _gaze_space(rng) -> dict:
    """A draw of the six parameters the gaze reaches depend on at once (--gaze-tail)."""
    return {"kappa_gaze": round(_log_uniform(rng, 120, 600), 1),
            "gaze_dt": float(rng.choice([0.0, 0.011, 0.0167, 0.0209, 0.0333])),
            "gaze_cone": round(float(rng.uniform(0.07, 0.15)), 3),
            "commit": round(float(rng.uniform(0.7, 0.9)), 3),
            "transition_dt": float(rng.choice([0.0, 0.0167, 0.0383, 0.06])),
            "unknown_margin": round(float(rng.uniform(1.5, 4.5)), 3)}


FIXATION_GRID = {"commit_heading": (0.55, 0.6, 0.65), "fixation_lead": (0.0, 0.03, 0.05, 0.08)}
"""--fixation-grid's candidates for the heading gate (the rest gate as in the preset; it came from the grid
window (0.1, 0.16, 0.25) s x commit_fixation (0.6, 0.65, 0.7) x speed (0.4, 0.6, 0.8) rad/s before the
heading gate existed): every combination, on the gaze reaches."""


def _gaze_tail(reaches, draws: list[dict], base: dict | None = None) -> None:
    """The ``hair`` preset (with ``base`` changed, e.g. from --start) with each of ``draws`` (parameter
    changes; {} is the preset) on the gaze reaches only, each printed with its wrong commits and the
    number that lock late (after the hand sets off) and the 95th to 99.5th percentiles of its lock
    fraction (the tail in which a suite's median lock falls: about half of a suite's reaches have gaze,
    and those without lock later than any of them), then the front: per number of wrong commits, the
    draw with the earliest 99th percentile among those with no more."""
    gaze = [r for r in reaches if r.condition.gaze]
    print(f"{len(gaze)} gaze reaches")
    results = []
    for k, params in enumerate(draws):
        rows = evaluate(gaze, [Entry("hair", preset="hair", params={**(base or {}), **params})], jobs=JOBS)
        lock = np.array([r["lock_fraction"] for r in rows])
        wrong = sum(r["wrong_commit"] for r in rows)
        accurate = all(r["final_correct"] for r in rows)
        q = np.quantile(lock, [0.95, 0.97, 0.99, 0.995])
        results.append((wrong, float(q[2]), accurate, params))
        print(f"  {'preset' if not params else f'draw {k}'}: wrong {wrong}, late {int((lock > 0).sum())}, "
              "lock p95/p97/p99/p99.5 "
              + "/".join(f"{x:.3f}" for x in q) + ("" if accurate else ", not all final-correct") + f"  {params}",
              flush=True)
    print("front (at most this many wrong commits: earliest 99th percentile):")
    for w in sorted({d[0] for d in results}):
        best = min((d for d in results if d[0] <= w and d[2]), key=lambda d: d[1], default=None)
        if best is not None:
            print(f"  <= {w}: p99 {best[1]:.3f}  {best[3] or 'the preset'}")


def _coordinates(text: str) -> tuple[str, ...]:
    """--params: a comma-separated subset of :data:`COORDINATES`, or a clear error naming the unknown."""
    keys = tuple(k.strip() for k in text.split(",") if k.strip())
    unknown = [k for k in keys if k not in COORDINATES]
    if not keys or unknown:
        raise argparse.ArgumentTypeError(f"--params must name parameters of {list(COORDINATES)}, got {text!r}")
    return keys


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--trials", type=int, default=150)
    parser.add_argument("--peer-trials", type=int, default=30)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--only", choices=["hair", "peers"], default=None)
    parser.add_argument("--around", action="store_true", help="search near the current hair preset")
    parser.add_argument("--coordinate", type=int, default=0, metavar="PASSES",
                        help="instead: coordinate search from the current hair preset, at most this many passes")
    parser.add_argument("--wrong-weight", type=float, default=quality.WRONG_WEIGHT,
                        help="weight of wrong commits in the score")
    parser.add_argument("--sessions", nargs="+", metavar="DIR",
                        help="tune on recorded sessions (folders with trace.csv, goals.json, reaches.csv) instead "
                             "of the suite's tuning half")
    parser.add_argument("--mean-weight", type=float, default=0.0,
                        help="also subtract this many times the mean lock fraction from the score")
    parser.add_argument("--dominance", action="store_true",
                        help="penalise 10 x the distance behind the best peer on each measure (peers at their "
                             "best thresholds, on the tuning half)")
    parser.add_argument("--suite-seeds", default="0",
                        help="tune on the tuning halves of these suites pooled (0,1,2,3 or 0-3; default 0)")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="worker processes")
    parser.add_argument("--start", nargs="+", default=[], metavar="K=V",
                        help="with --coordinate, --gaze-tail or --fixation-grid: start from the preset with "
                             "these parameters changed")
    parser.add_argument("--dominance-weight", type=float, default=10.0,
                        help="with --dominance: the weight of the distance behind the best peers (default 10)")
    parser.add_argument("--resampled-median", action="store_true",
                        help="score the median lock fraction as its expectation over resampled suites")
    parser.add_argument("--params", type=_coordinates, default=COORDINATES, metavar="K,K,...",
                        help="with --coordinate: move only these parameters (default: all of them)")
    parser.add_argument("--gaze-tail", type=int, default=0, metavar="TRIALS",
                        help="instead: random draws of the gaze parameters on the gaze reaches only, their "
                             "wrong commits against the tail of their lock fractions")
    parser.add_argument("--fixation-grid", action="store_true",
                        help="instead: the fixation commitment's grid (FIXATION_GRID) on the gaze reaches only")
    parser.add_argument("--shortfall", action="store_true",
                        help="penalise the distance from the issue's targets (10 x shortfall) in the score")
    args = parser.parse_args()
    global WRONG_WEIGHT, SHORTFALL, MEAN_WEIGHT, JOBS, RESAMPLED, DOMINANCE_WEIGHT
    WRONG_WEIGHT, SHORTFALL, MEAN_WEIGHT, JOBS = args.wrong_weight, args.shortfall, args.mean_weight, args.jobs
    RESAMPLED, DOMINANCE_WEIGHT = args.resampled_median, args.dominance_weight
    rng = np.random.default_rng(args.seed)
    if args.sessions:
        reaches = load_sessions(args.sessions)
        print(f"tuning on {len(reaches)} reaches of {len(args.sessions)} recorded session(s)")
    else:
        seeds = parse_seeds(args.suite_seeds)
        reaches = make_suites(seeds=seeds, split="tune")
        print(f"tuning on {len(reaches)} reaches of the tuning half (suite seeds {seeds})")
    if args.dominance:
        FRONTIER.update(_frontier(reaches))
        print("best peer values to beat:", {k: round(v, 3) for k, v in FRONTIER.items()})
    overrides = dict(kv.partition("=")[::2] for kv in args.start)
    if args.gaze_tail or args.fixation_grid:
        if args.fixation_grid:
            keys = list(FIXATION_GRID)
            off = [{"commit_heading": None}, {"commit_fixation": None}, {"commit_fixation": None, "commit_heading": None}]
            draws = [{}, *off] + [dict(zip(keys, values)) for values in itertools.product(*FIXATION_GRID.values())]
        else:
            draws = [{}] + [_gaze_space(rng) for _ in range(args.gaze_tail)]
        _gaze_tail(reaches, draws, overrides)
        return
    results = {}
    if args.coordinate:
        import dataclasses

        from hair.estimation.presets import resolve_params

        start = dataclasses.asdict(resolve_params("hair", **overrides))
        results["hair"] = _coordinate(reaches, args.coordinate, start, args.params)
    elif args.only in (None, "hair"):
        space = _around_hair if args.around else _hair_params
        results["hair"] = _search("hair", lambda p: Entry("hair", preset="paper", params=p), space, reaches, args.trials, rng)
    if args.only in (None, "peers") and not args.coordinate:
        for name, space in PEER_SPACES.items():
            results[name] = _search(name, lambda p, n=name: Entry(n, peer=n, params=p), space, reaches, args.peer_trials, rng)
    print("\nbest on the " + ("recorded sessions:" if args.sessions else "tuning half:"))
    for name, (params, row) in results.items():
        print(f"  {name}: {params}  ->  {row['estimator']}: acc {row['final_accuracy']:.3f}, lock "
              f"{row['median_lock_fraction']:.3f}, wrong {row['wrong_commits']:.3f}")


if __name__ == "__main__":
    main()
