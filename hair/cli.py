"""The ``hair`` command."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from hair.errors import HairError, InvalidInputError

__all__ = ["main", "parse_params"]


def parse_params(items: Sequence[str] | None) -> dict[str, str]:
    """``["alpha=0.2", "m=5"]`` -> ``{"alpha": "0.2", "m": "5"}``; values are typed by the preset."""
    out: dict[str, str] = {}
    for item in items or ():
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise InvalidInputError(f"--param must look like key=value, got {item!r}")
        out[key.strip()] = value.strip()
    return out


def _cmd_estimate(args: argparse.Namespace) -> int:
    from hair.estimation import GoalEstimator
    from hair.estimation.metrics import estimate_segments
    from hair.trace import read_goals, read_trace, write_estimates

    goals = read_goals(args.goals)
    observations = read_trace(args.trace)
    estimator = GoalEstimator(goals, preset=args.preset, **parse_params(args.param))
    estimates = estimator.run(observations)
    if args.output:
        write_estimates(args.output, estimates)
    updates = sum(e.updated for e in estimates)
    print(f"{len(observations)} samples, {updates} updates, goals {list(estimator.goal_ids)}, preset {args.preset}")
    k = 0
    for seg in estimate_segments(estimates):
        peak = 0.0
        while k < len(estimates) and estimates[k].t <= seg.t_end and (estimates[k].state == seg.state or peak == 0.0):
            peak = max(peak, estimates[k].prob(seg.state))
            k += 1
        print(f"  {seg.t_start:7.3f} - {seg.t_end:7.3f} s  {seg.state:<12} (peak p {peak:.2f})")
    if args.output:
        print(f"wrote {args.output}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="hair", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    est = sub.add_parser("estimate", help="replay an HMD trace through the goal estimator")
    est.add_argument("trace", help="trace CSV (see hair.trace)")
    est.add_argument("--goals", required=True, help="goals file (.json or .toml)")
    est.add_argument("--preset", default="paper", help="estimator preset (default: paper)")
    est.add_argument("--param", action="append", metavar="K=V", help="override one estimator parameter")
    est.add_argument("-o", "--output", help="write per-sample probabilities and state to this CSV")
    est.set_defaults(func=_cmd_estimate)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except HairError as exc:
        print(f"hair: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
