"""``hair bench quality`` and ``hair bench reach``: estimators side by side, one reach drawn."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from hair.cli.common import plural
from hair.errors import InvalidInputError
from hair.human.model import HUMANS


def cmd_bench_quality(args: argparse.Namespace) -> int:
    from hair.bench.quality import evaluate, label, preset_entry, resolve, summarise, variant, write_csv
    from hair.bench.quality_plots import plot_summary, plot_tradeoff
    from hair.bench.report import by_group_report, overall_report, verdict_report

    entries = resolve([n.strip() for n in args.estimators.split(",")] if args.estimators else None)
    entries += [variant(v) for v in args.variant or ()]
    entries += [preset_entry(Path(p).stem, p) for p in args.preset or ()]
    names = [e.name for e in entries]
    if len(set(names)) != len(names):
        raise InvalidInputError(f"estimator names must differ, got {names}")
    reaches, tag = _bench_reaches(args)
    title = _announce(args, reaches, entries)
    if args.calibrate is None:
        rows = evaluate(reaches, entries, progress=not args.quiet, jobs=args.jobs)
    else:  # every estimator calibrated the same way, on reaches apart from those it is scored on
        rows = _calibrated(args, entries, reaches)
        tag += f"_calibrated{args.calibrate}"
    overall = summarise(rows)
    print(overall_report(overall))
    text, by_group = by_group_report(rows, overall, reaches)
    print(text)
    text, verdict_rows = verdict_report(rows, overall, len(reaches))
    if text:
        print(text)
    out = Path(args.out)
    csv_path = write_csv(overall + by_group, out / f"quality_{tag}.csv")
    per_reach = write_csv([{"estimator": label(r), **{k: v for k, v in r.items() if k not in ("estimator", "threshold")}}
                           for r in rows], out / f"quality_{tag}_reaches.csv")
    png = plot_summary(overall, out / f"quality_{tag}.png", title=title)
    tradeoff = plot_tradeoff(overall, out / f"quality_{tag}_tradeoff.png", title=title)
    verdicts_csv = write_csv(verdict_rows, out / f"quality_{tag}_verdicts.csv") if verdict_rows else None
    print(f"\nwrote {csv_path}, {per_reach} (every reach), "
          + (f"{verdicts_csv} (hair's verdicts with their intervals), " if verdicts_csv else "") + f"{png} and {tradeoff}")
    return 0


def _calibrated(args: argparse.Namespace, entries, reaches) -> list:
    """``--calibrate K``: each estimator fitted on chunks of K reaches and scored on the next chunk."""
    import sys

    from hair.bench.calibrate import CalibrationSpec, calibrated_rows

    spec = CalibrationSpec(trials=args.calibrate_trials)
    print(f"calibrating {len(entries)} estimators the same way: {spec.trials} trials on each chunk of "
          f"{args.calibrate} reaches, scored on the next chunk", file=sys.stderr, flush=True)
    say = (lambda line: None) if args.quiet else (lambda line: print(line, file=sys.stderr, flush=True))
    return calibrated_rows(entries, reaches, args.calibrate, spec, say)


def _announce(args: argparse.Namespace, reaches, entries) -> str:
    """Say what is scored; returns the figures' title."""
    from hair.bench.reaches import parse_seeds

    names = [e.name for e in entries]
    if args.sessions:
        print(f"{plural(len(reaches), 'reach', 'reaches')} of {plural(len(args.sessions), 'session folder')}"
              + (" and the reach suite, pooled and by source" if args.suite else "") + f"; estimators {names}")
        return (f"{plural(len(args.sessions), 'recorded session folder')}" + (" and the reach suite" if args.suite else "")
                + f", {plural(len(reaches), 'reach', 'reaches')}")
    seeds = parse_seeds(args.seed)
    print(f"{plural(len(reaches), 'reach', 'reaches')} ({args.split}), suite seed(s) {args.seed}; estimators {names}")
    title = f"reach suite, {args.split} half, {len(reaches)} reaches"
    return title + (f" (suite seeds {', '.join(map(str, seeds))})" if len(seeds) > 1 else "")


def _bench_reaches(args: argparse.Namespace):
    """The reaches ``hair bench quality`` scores for these arguments, and the tag of its file names."""
    from hair.bench.reaches import make_suites, parse_seeds
    from hair.bench.sessions import load_sessions, trials

    seeds = parse_seeds(args.seed)
    tag = args.split + ("_seeds" + "-".join(map(str, seeds)) if len(seeds) > 1 else "")
    if args.human != "measured":
        tag += f"_{args.human}"
    suite = (make_suites(args.n, seeds, None if args.split == "all" else args.split, args.human)
             if args.suite or not args.sessions else [])
    if args.sessions:
        sessions = load_sessions(args.sessions)
        if args.trials:
            sessions = trials(sessions, args.trials)
        return sessions + suite, ("trials" if args.trials else "sessions") + (f"_and_{tag}" if suite else "")
    if args.trials:
        raise InvalidInputError("--trials cuts recorded sessions into trials: give --sessions too")
    return suite, tag


def cmd_bench_reach(args: argparse.Namespace) -> int:
    from hair.bench.quality import resolve
    from hair.bench.reach_plot import pick, plot_reach, run

    reaches, tag = _bench_reaches(args)
    reach = pick(reaches, args.index)
    entries = resolve([n.strip() for n in args.estimators.split(",")])
    print(f"reach {args.index} of {len(reaches)} ({tag}): truth {reach.truth}; "
          + ", ".join(f"{k} {v}" for k, v in reach.condition.groups().items()))
    runs = [run(entry, reach) for entry in entries]
    for entry, one in zip(entries, runs):
        for thr, (lock, wrong) in one.marks.items():
            name = entry.name if thr is None else f"{entry.name}@{thr:g}"
            print(f"  {name:<24} lock fraction {lock:.3f}" + ("  wrong commit" if wrong else ""))
    out = Path(args.o) if args.o else Path("runs/bench") / f"reach_{tag}_{args.index}.png"
    print(f"wrote {plot_reach(reach, entries, out, runs=runs)}")
    return 0


def _reach_arguments(parser: argparse.ArgumentParser) -> None:
    """The options that pick the benchmark's reaches (``hair bench quality`` and ``hair bench reach``)."""
    parser.add_argument("--split", choices=["tune", "held-out", "all"], default="held-out")
    parser.add_argument("--sessions", nargs="+", metavar="DIR",
                        help="recorded sessions instead of the reach suite: folders with trace.csv, "
                             "goals.json and reaches.csv (every hair run folder is one; a folder of them, as "
                             "hair import writes, stands for those in it)")
    parser.add_argument("--trials", type=float, nargs="?", const=0.3, default=None, metavar="LEAD_S",
                        help="with --sessions: score each reach on its own, cut out of its session from LEAD_S "
                             "before it sets off (default 0.3 s), as trial-based studies record them")
    parser.add_argument("--suite", action="store_true",
                        help="with --sessions: score the reach suite too, reported by source and pooled")
    parser.add_argument("--human", choices=sorted(HUMANS), default="measured",
                        help="the reach suite's worker: measured on real people (default) or ideal (the model "
                             "of the earlier figures)")
    parser.add_argument("--n", type=int, default=1200, help="reaches generated before the split (default 1200)")
    parser.add_argument("--seed", default="0", help="suite seed, or several pooled: 0,1,2,3 or 0-3 (default 0)")


def cmd_bench_safety(args: argparse.Namespace) -> int:
    import json

    from hair.bench.quality import write_csv
    from hair.bench.reaches import parse_seeds
    from hair.bench.safety import CONFIGS, SCENARIOS, bench_safety, plot_safety, summarise_safety
    from hair.formats.outputs import atomic_write_text

    scenarios = [n.strip() for n in args.scenarios.split(",")] if args.scenarios else list(SCENARIOS)
    seeds = parse_seeds(args.seeds)
    out = Path(args.out)
    print(f"{len(scenarios)} scenarios x {len(CONFIGS)} behaviour/mode pairs x {len(seeds)} seeds "
          f"= {len(scenarios) * len(CONFIGS) * len(seeds)} runs on {args.jobs} process(es)")
    rows = bench_safety(scenarios, seeds, CONFIGS, jobs=args.jobs, progress=not args.quiet)
    summary = summarise_safety(rows)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(rows, out / "safety_runs.csv")
    atomic_write_text(out / "safety_summary.json", json.dumps(summary, indent=2) + "\n")
    plot_safety(rows, out / "safety_throughput.png")
    print(f"\n{'behaviour':<10}{'layer':<7}{'runs':>5}{'contacts':>9}{'violations':>11}{'moving margin':>14}"
          f"{'stopped s':>10}{'slowed s':>9}{'goals/min':>10}{'cost us':>9}")
    for r in summary["configs"]:
        print(f"{r['behaviour']:<10}{r['mode']:<7}{r['runs']:>5}{r['contacts']:>9}{r['violations']:>11}"
              f"{r['least_moving_margin_m']:>14.3f}{r['time_stopped_s']:>10.2f}{r['time_slowed_s']:>9.2f}"
              f"{r['throughput_per_min']:>10.2f}{r['layer_cost_us_mean']:>9.1f}")
    print()
    for name, target in summary["targets"].items():
        print(f"  {'met    ' if target['met'] else 'NOT met'}  {name}: "
              + ", ".join(f"{k} {v}" for k, v in target.items() if k != "met"))
    print(f"wrote {out / 'safety_runs.csv'}, {out / 'safety_summary.json'}, {out / 'safety_throughput.png'}")
    return 0


def add_parser(sub) -> None:
    """The ``bench`` command's flags."""
    bench = sub.add_parser("bench", help="benchmarks")
    bench_sub = bench.add_subparsers(dest="bench", required=True)
    quality = bench_sub.add_parser("quality", help="estimators side by side on the reach suite")
    _reach_arguments(quality)
    quality.add_argument("--estimators", help="comma-separated names (default: all)")
    quality.add_argument("--variant", action="append", metavar="NAME=BASE[:K=V,...]",
                         help="also an estimator BASE with these parameters, under NAME (repeatable), e.g. "
                              "fast=hair:commit=0.7,kappa_gaze=300")
    quality.add_argument("--preset", action="append", metavar="FILE",
                         help="a preset file (hair tune's, hair calibrate's) as one more estimator, named after the "
                              "file (repeatable)")
    quality.add_argument("--calibrate", type=int, metavar="K",
                         help="calibrate every estimator the same way: fitted (its parameters, and a peer's threshold) "
                              "on chunks of K reaches and scored on the next chunk, so each reach is scored once by "
                              "fits that never saw it (docs/calibration.md)")
    quality.add_argument("--calibrate-trials", type=int, default=60, metavar="N",
                         help="with --calibrate: Optuna trials per fit (default 60)")
    quality.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                         help="worker processes (default: one per core; the figures do not depend on it)")
    quality.add_argument("-o", "--out", default="runs/bench", help="folder for the CSV and the chart")
    quality.add_argument("--quiet", action="store_true")
    quality.set_defaults(func=cmd_bench_quality, outputs=[("out", "dir", "--out")])
    reach = bench_sub.add_parser("reach", help="draw the estimators' probabilities over one reach of the benchmark")
    reach.add_argument("index", type=int, help="the reach's index (column reach of quality_<split>_reaches.csv)")
    _reach_arguments(reach)
    reach.add_argument("--estimators", default="hair,angle_filter_gaze,cost_inference",
                       help="comma-separated names (default: hair,angle_filter_gaze,cost_inference)")
    reach.add_argument("-o", help="figure file (.png, .svg, .pdf; default runs/bench/reach_<split>_<index>.png)")
    reach.set_defaults(func=cmd_bench_reach, outputs=[("o", "image", "-o")])
    safety = bench_sub.add_parser("safety", help="behaviours x safety modes x scenarios x seeds: contacts, "
                                                 "violations, margins and throughput (docs/safety.md)")
    safety.add_argument("--scenarios", help="comma-separated scenarios with an arm (default: the shared bench's "
                                            "three and four of the paper cell's)")
    safety.add_argument("--seeds", default="0-19", help="seeds: 0-19 (default), 0,1,2 or 3")
    safety.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="worker processes (default: one per core)")
    safety.add_argument("-o", "--out", default="runs/bench", help="folder for the table, the summary and the figure")
    safety.add_argument("--quiet", action="store_true")
    safety.set_defaults(func=cmd_bench_safety, outputs=[("out", "dir", "--out")])
