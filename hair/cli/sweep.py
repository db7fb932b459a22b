"""``hair sweep``: scenarios x a parameter grid x seeds, headless, into one results table."""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
from pathlib import Path

from hair.errors import InvalidInputError


def cmd_sweep(args: argparse.Namespace) -> int:
    from hair.bench.reaches import parse_seeds
    from hair.sweep import SweepSpec, load_spec, parse_grid, run_sweep

    if args.spec:
        spec = load_spec(args.spec)
        spec = _overridden(spec, args)
    else:
        if not args.scenario:
            raise InvalidInputError("give a spec file (SPEC.toml) or at least one --scenario")
        grid = parse_grid(args.grid)
        if args.preset:
            if "preset" in grid:
                raise InvalidInputError("--preset and --grid preset=... both given")
            grid = {"preset": (args.preset,), **grid}
        spec = SweepSpec("flags", tuple(args.scenario), grid, tuple(parse_seeds(args.seeds or "0")), args.record)
    out = Path(args.out) if args.out else Path("runs") / "sweeps" / spec.name
    runs = spec.runs()
    print(f"sweep {spec.name}: {len(spec.scenarios)} scenario(s) x {len(runs) // (len(spec.scenarios) * len(spec.seeds))} "
          f"grid point(s) x {len(spec.seeds)} seed(s) = {len(runs)} runs, backend {args.backend}"
          + (f" at {args.address}" if args.address else f", {args.jobs} job(s)") + f" -> {out}")
    try:
        rows = run_sweep(spec, out, backend=args.backend, jobs=args.jobs, address=args.address,
                         progress=not args.quiet)
    except KeyboardInterrupt:
        print(f"interrupted; the finished runs are in {out / 'results.parquet'} (rerun to finish the rest)",
              file=sys.stderr)
        return 130
    failed = [r for r in rows if r.get("status") != "ok"]
    print(f"{len(rows) - len(failed)} of {len(runs)} runs ok, {len(failed)} failed; table: {out / 'results.parquet'} "
          f"and {out / 'results.csv'}")
    for r in failed[:10]:
        print(f"  failed {r['run']}: {r.get('error')}")
    return 1 if failed else 0


def _overridden(spec, args: argparse.Namespace):
    """The spec with the fields the flags give in place of its own (a study tried small first, without
    editing its file), said on stderr."""
    from hair.bench.reaches import parse_seeds
    from hair.sweep import parse_grid

    overrides = {}
    if args.scenario:
        overrides["scenarios"] = tuple(args.scenario)
    if args.seeds:
        overrides["seeds"] = tuple(parse_seeds(args.seeds))
    if args.grid or args.preset:
        grid = {**spec.grid, **parse_grid(args.grid or [])}
        if args.preset:
            grid["preset"] = (args.preset,)
        overrides["grid"] = grid
    if args.record:
        overrides["record"] = True
    if not overrides:
        return spec
    print(f"sweep {spec.name}: from {args.spec} with {', '.join(sorted(overrides))} from the flags", file=sys.stderr)
    return dataclasses.replace(spec, **overrides)


def add_parser(sub) -> None:
    """The ``sweep`` command's flags."""
    sweep = sub.add_parser("sweep", help="scenarios x a parameter grid x seeds, headless, into one results table")
    sweep.add_argument("spec", nargs="?", help="a sweep spec (TOML, e.g. scenarios/sweeps/paper_alpha.toml)")
    sweep.add_argument("--scenario", action="append",
                       help="a scenario to sweep (repeatable); with a spec, in place of its scenarios")
    sweep.add_argument("--grid", action="append", metavar="K=V1,V2,...",
                       help="an estimator parameter, or preset, human or safety, and its values (repeatable); with a "
                            "spec, in place of that key of its grid")
    sweep.add_argument("--seeds", help="seeds: 0-9, 0,1,2 or 3 (default 0; with a spec, in place of its seeds)")
    sweep.add_argument("--preset", help="estimator preset of every run (default hair)")
    sweep.add_argument("--record", action="store_true", help="write each run's recording.rrd too (off by default)")
    sweep.add_argument("--backend", choices=("local", "ray"), default="local",
                       help="local: a process pool (default); ray: Ray tasks (pip install -e '.[scale]')")
    sweep.add_argument("--address", help="with --backend ray: the cluster's address (default: start a local Ray)")
    sweep.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                       help="processes (local) or CPUs of a local Ray (default: one per core)")
    sweep.add_argument("-o", "--out", help="folder of the runs and the table (default runs/sweeps/NAME)")
    sweep.add_argument("--quiet", action="store_true", help="no progress bar")
    sweep.set_defaults(func=cmd_sweep, outputs=[("out", "dir", "--out")])
