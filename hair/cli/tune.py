"""``hair tune``: search the estimator's parameters with Optuna; the best written as a preset file."""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import os
import sys
from pathlib import Path

from hair.errors import InvalidInputError
from hair.human.model import HUMANS


def cmd_tune(args: argparse.Namespace) -> int:
    from hair.bench.quality import WRONG_WEIGHT
    from hair.bench.tune import (
        DEFAULT_PARAMS,
        TuneSpec,
        default_ranges,
        held_out_report,
        parse_ranges,
        require_optuna,
        storage_path_check,
        tune,
        write_preset,
    )
    from hair.estimation import resolve_params

    require_optuna()
    output = Path(args.output)
    output.parent.mkdir(parents=True, exist_ok=True)  # checked writable before; the study goes beside it
    storage = args.storage or str(output.with_suffix(".db"))
    storage_path_check(storage)
    names = [n.strip() for n in args.params.split(",") if n.strip()] if args.params else list(DEFAULT_PARAMS)
    ranges = default_ranges(resolve_params(args.base), names, parse_ranges(args.range or ()))
    spec = TuneSpec(storage=storage, study="-", ranges=tuple(ranges), base=args.base,
                    sessions=tuple(map(tuple, args.sessions or ())),
                    held_out=tuple(map(tuple, args.held_out or ())), suite=not args.no_suite,
                    n=args.n, human=args.human, reaches=args.reaches,
                    wrong_allowed=args.wrong_allowed, wrong_weight=WRONG_WEIGHT if args.wrong_weight is None else args.wrong_weight, seed=args.seed,
                    jobs=args.jobs)
    # A study per parameter set and data: another --params or other data is a new study, never a resumed one.
    study = args.study or f"{output.stem}-{hashlib.sha256(spec.fingerprint().encode()).hexdigest()[:8]}"
    spec = dataclasses.replace(spec, study=study)
    print(f"tune {args.base}: {', '.join(r.name for r in ranges)}; {args.n_trials} trial(s) over {args.workers} "
          f"worker(s) ({args.backend}); study {study!r} in {storage}", file=sys.stderr)
    try:
        result = tune(spec, args.n_trials, workers=args.workers, backend=args.backend, address=args.address)
    except KeyboardInterrupt:
        print(f"interrupted; the finished trials are in {storage} (rerun the same command to go on)",
              file=sys.stderr)
        return 130
    finished = [t for t in result.trials if t.value is not None]
    if not finished:
        raise InvalidInputError(f"tune: no trial of study {study!r} finished")
    best = result.best_trial
    path = write_preset(args.output, spec, result)
    print(f"\nbest: trial {best.number} of {len(result.trials)}, score {best.value:.4f} on the tuning data")
    for name, value in best.params.items():
        print(f"  {name} = {value:.6g}")
    print(f"wrote {path} (use it as --preset {path})")
    rows = held_out_report(spec, dict(best.params))
    if rows:
        print("\nheld out (never seen by the search): final accuracy / median lock / wrong commits, score")
        for r in rows:
            print(f"  {r['source']:<40} {r['estimator']:<16} {r['reaches']:>5}  {r['final_accuracy']:.3f} / "
                  f"{r['median_lock_fraction']:.3f} / {r['wrong_commits']:.3f}  {r['score']:+.3f}")
    return 0


def add_parser(sub) -> None:
    """The ``tune`` command's flags."""
    tune = sub.add_parser("tune", help="search the estimator's parameters with Optuna on the quality benchmark's "
                                       "score; write the best as a preset file")
    tune.add_argument("-o", "--output", default="tuned.toml",
                      help="the preset file to write (.toml; load it with --preset FILE; default tuned.toml)")
    tune.add_argument("--storage", default=None,
                      help="the study's storage: an SQLite file (default: beside -o, its name with .db) or an RDB URL; "
                           "rerunning the same command resumes it, and several processes or Ray workers share it")
    tune.add_argument("--study", help="the study's name in the storage (default: the output file's stem and a hash of "
                                      "the parameters, ranges, data and score; a study made otherwise is refused)")
    tune.add_argument("--trials", dest="n_trials", type=int, default=50, help="trials to run (default 50)")
    tune.add_argument("--base", default="hair", help="the preset to start from and change (a name or a preset file)")
    tune.add_argument("--params", help="comma-separated parameters to search (default: the hand path's evidence and "
                                       "commitment, hair.bench.tune.DEFAULT_PARAMS)")
    tune.add_argument("--range", action="append", metavar="NAME=LOW:HIGH",
                      help="a parameter's search range (repeatable; default base / 3 to base x 3, log-uniform)")
    tune.add_argument("--sessions", action="append", nargs="+", metavar="DIR",
                      help="recorded sessions to tune on, one source (a folder of sessions stands for those in it); "
                           "repeat the flag for several sources")
    tune.add_argument("--held-out", action="append", nargs="+", metavar="DIR",
                      help="recorded sessions held out, scored at the end only (as --sessions)")
    tune.add_argument("--reaches", choices=("whole", "trials", "both"), default="whole",
                      help="score the sessions whole (default), as trials (each reach that sets off away from the "
                           "goals cut out on its own: for goal-to-goal recordings) or both")
    tune.add_argument("--no-suite", action="store_true", help="leave the reach suite out (tune on sessions alone)")
    tune.add_argument("--n", type=int, default=1200, help="reaches of the suite, both halves (default 1200)")
    tune.add_argument("--human", choices=sorted(HUMANS), default="measured", help="the suite's worker (default measured)")
    tune.add_argument("--wrong-weight", type=float, default=None,
                      help="lock-fraction points one wrong commit costs in the score (default the benchmark's)")
    tune.add_argument("--wrong-allowed", type=float, default=0.03,
                      help="the share of wrong commits the score forgives (default 0.03; 0: the benchmark's score)")
    tune.add_argument("--seed", type=int, default=0, help="the sampler's seed (default 0)")
    tune.add_argument("--workers", type=int, default=1, help="processes (or Ray tasks) sharing the study (default 1)")
    tune.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                      help="processes each trial spreads its reaches over (default: one per core)")
    tune.add_argument("--backend", choices=("local", "ray"), default="local",
                      help="local: processes on this machine (default); ray: Ray tasks (pip install -e '.[scale]')")
    tune.add_argument("--address", help="with --backend ray: the cluster's address (default: start a local Ray)")
    tune.set_defaults(func=cmd_tune, outputs=[("output", ".toml", "-o")])
