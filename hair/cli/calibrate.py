"""``hair calibrate RECORDING... -o preset.toml``: recordings of the people and cell to serve, to a preset
fitted to them, with its held-out score against the default (docs/calibration.md)."""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

_MEASURES = (("final_accuracy", "final accuracy", "{:.2f}"), ("median_lock_fraction", "median lock", "{:.2f}"),
             ("wrong_commits", "wrong commits", "{:.3f}"))


def cmd_calibrate(args: argparse.Namespace) -> int:
    from hair.bench.calibrate import CalibrationSpec, calibrate
    from hair.bench.sessions import load_sessions
    from hair.bench.tune import DEFAULT_PARAMS
    from hair.importers.recordings import recorded_sessions
    from hair.importers.session import SessionOptions

    names = tuple(n.strip() for n in args.params.split(",") if n.strip()) if args.params else DEFAULT_PARAMS
    spec = CalibrationSpec(base=args.base, params=names, folds=args.folds, trials=args.trials,
                           wrong_allowed=args.wrong_allowed, seed=args.seed,
                           **({} if args.wrong_weight is None else {"wrong_weight": args.wrong_weight}))
    with tempfile.TemporaryDirectory(prefix="hair-calibrate-") as work:
        folders = recorded_sessions(args.recordings, work, goals=args.goals, options=SessionOptions(rate=args.rate),
                                    head=not args.no_head, hand=args.hand)
        reaches = _reaches(load_sessions(folders), args.reaches)
        print(f"calibrate {args.base}: {len(reaches)} labelled reaches in {len(folders)} session(s); "
              f"{spec.folds}-fold, {spec.trials} trials per fit, {len(names)} parameters", file=sys.stderr, flush=True)
        result = calibrate(spec, reaches)
    _report(spec, result)
    path = _write(args.output, spec, result)
    print(f"wrote {path} (use it as --preset {path})")
    return 0


def _reaches(reaches: list, how: str) -> list:
    """The reaches scored: the sessions whole, or each reach that sets off away from the goals on its own."""
    if how == "whole":
        return reaches
    from hair.bench.sessions import starts_away, trials

    return trials(starts_away(reaches))


def _report(spec, result) -> None:
    """The held-out table: the default and the calibrated estimator on the reaches each fold held out."""
    print(f"\nheld out ({result.reaches} reaches, {spec.folds}-fold: each reach scored by a fit that never saw it)")
    print(f"  {'':<12}" + "".join(f"{title:>16}" for _, title, _ in _MEASURES))
    for name in ("default", "calibrated"):
        row = result.held_out[name]
        print(f"  {name:<12}" + "".join(f"{fmt.format(row[key]):>16}" for key, _, fmt in _MEASURES))
    cells = []
    for key, title, fmt in _MEASURES:
        diff, lo, hi = result.intervals[key]
        signed = fmt.replace("{:", "{:+")
        cells.append(f"{signed.format(diff)} [{signed.format(lo)}, {signed.format(hi)}]")
    print("  calibrated - default, 95% paired-bootstrap interval: " + "; ".join(
        f"{title} {cell}" for (_, title, _), cell in zip(_MEASURES, cells)))
    print("\nthe preset, fitted on every reach:")
    for name, value in result.params.items():
        print(f"  {name} = {value:.6g}")


def _write(output: str, spec, result) -> Path:
    from hair.estimation.presets import preset_parts, preset_text
    from hair.formats.outputs import atomic_write_text

    base, changed = preset_parts(spec.base)
    held = result.held_out
    comment = (f"hair calibrate: {spec.base} fitted to {result.reaches} reaches ({spec.trials} trials).\n"
               f"Held out ({spec.folds}-fold), final / median lock / wrong: default "
               f"{held['default']['final_accuracy']:.2f} / {held['default']['median_lock_fraction']:.2f} / "
               f"{held['default']['wrong_commits']:.3f}, calibrated {held['calibrated']['final_accuracy']:.2f} / "
               f"{held['calibrated']['median_lock_fraction']:.2f} / {held['calibrated']['wrong_commits']:.3f}.")
    return atomic_write_text(output, preset_text(base, {**changed, **result.params}, comment))


def add_parser(sub) -> None:
    """The ``calibrate`` command's flags."""
    cal = sub.add_parser("calibrate", help="fit the estimator to recordings of the people and cell it serves: a preset "
                                           "file, with its held-out score against the default")
    cal.add_argument("recordings", nargs="+", metavar="RECORDING",
                     help="session folders (at any depth; hair import, hair live --record), Vicon CSV or BVH files, "
                          "or trace CSVs (with --goals)")
    cal.add_argument("-o", "--output", required=True, help="the preset file to write (.toml; load it with --preset FILE)")
    cal.add_argument("--goals", help="a goals file for trace CSVs and motion files (default for motion files: where "
                                     "the hands rested)")
    cal.add_argument("--rate", type=float, help="motion files: resample to this HMD rate [Hz] (default their own)")
    cal.add_argument("--hand", choices=("right", "left", "both"), default="both", help="motion files: the hands read")
    cal.add_argument("--no-head", action="store_true", help="motion files: no head (a cell without gaze)")
    cal.add_argument("--reaches", choices=("whole", "trials"), default="whole",
                     help="score the sessions whole (default), or each reach that sets off away from the goals on "
                          "its own (trials, as trial-based studies record them)")
    cal.add_argument("--base", default="hair", help="the preset to fit and compare with (a name or a preset file)")
    cal.add_argument("--params", help="comma-separated parameters to fit (default: hair tune's)")
    cal.add_argument("--folds", type=int, default=3, help="k of the k-fold held-out score (default 3)")
    cal.add_argument("--trials", type=int, default=60, help="Optuna trials per fit, k + 1 fits (default 60)")
    cal.add_argument("--wrong-weight", type=float, default=None,
                     help="lock-fraction points one wrong commit costs in the score (default the benchmark's, 10)")
    cal.add_argument("--wrong-allowed", type=float, default=0.03,
                     help="the share of wrong commits the score forgives (default 0.03, as hair tune)")
    cal.add_argument("--seed", type=int, default=0, help="the fold split's and the sampler's seed (default 0)")
    cal.set_defaults(func=cmd_calibrate, outputs=[("output", ".toml", "-o")])

