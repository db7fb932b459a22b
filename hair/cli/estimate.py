"""``hair estimate``: replay a trace (or a live stream) through the goal estimator."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hair.cli.common import bad_rows, parse_params, print_actions, print_segments
from hair.errors import InvalidInputError


def _estimate_adapting(args: argparse.Namespace, goals) -> int:
    """``--adapt``: the trace replayed sample by sample through an estimator that re-tunes itself between
    reaches (:class:`hair.bench.adapt.AdaptiveEstimator`), its changes said and marked in the table."""
    from hair.bench.adapt import AdaptiveEstimator
    from hair.estimation import TwoHandEstimator
    from hair.formats.estimates import write_estimates
    from hair.formats.trace import read_trace

    if args.trace == "-":
        raise InvalidInputError("--adapt replays a trace file, not a live stream (trace -)")
    observations = read_trace(args.trace, bad_rows(args))
    if TwoHandEstimator.wanted(observations):
        raise InvalidInputError(f"--adapt follows one hand; {args.trace} tracks both (import it with one hand)")
    adaptive = AdaptiveEstimator(goals, args.preset, parse_params(args.param))
    estimates = adaptive.run(observations)
    if args.output:
        write_estimates(args.output, estimates, params_version=adaptive.versions)
    print(f"{len(observations)} samples, {len(adaptive.completed())} completed reaches, "
          f"{len(adaptive.changes)} change(s) of parameters (preset {args.preset})")
    for change in adaptive.changes:
        print(f"  at {change.t:.2f} s, on {change.reaches} reaches: held-out score {change.score_before:+.3f} -> "
              f"{change.score_after:+.3f}")
    print_segments(estimates)
    if args.adapt_save:
        from hair.estimation.presets import preset_parts, preset_text
        from hair.formats.outputs import atomic_write_text

        base, changed = preset_parts(args.preset)
        path = atomic_write_text(args.adapt_save, preset_text(base, {**changed, **adaptive.params},
                                                             f"hair estimate --adapt over {args.trace}"))
        print(f"wrote the adapted preset {path}")
    return 0


def cmd_estimate(args: argparse.Namespace) -> int:
    import numpy as np

    from hair.estimation import GoalEstimator, TwoHandEstimator
    from hair.estimation.metrics import score_reaches
    from hair.estimation.reader import HmdReader
    from hair.formats.estimates import write_estimates
    from hair.formats.trace import read_goals, read_reaches, read_trace

    goals = read_goals(args.goals)
    estimator = GoalEstimator(goals, preset=args.preset, **parse_params(args.param))
    if args.adapt:
        return _estimate_adapting(args, goals)
    if args.trace == "-":
        if args.reaches:
            raise InvalidInputError("--reaches scores a trace file, not a live stream (trace -)")
        return _estimate_live(estimator, args)
    observations = read_trace(args.trace, bad_rows(args))
    if args.gaze == "eyes":  # the eye tracker's ray as the gaze, where the trace has one
        if not any(o.eye_origin is not None for o in observations):
            raise InvalidInputError(f"--gaze eyes: {args.trace} has no eye-gaze columns (eye_x ... eye_dz) with a value")
        observations = [o.with_eyes() for o in observations]
    reader = HmdReader.for_trace(estimator, observations)
    estimator = reader.estimator
    hands = "both hands" if isinstance(estimator, TwoHandEstimator) else "one hand"
    labelled = read_reaches(args.reaches) if args.reaches else None
    if labelled:
        unknown = sorted({r.goal for r in labelled} - set(estimator.goal_ids))
        if unknown:
            raise InvalidInputError(f"{args.reaches}: unknown goal(s) {unknown}; goals: {list(estimator.goal_ids)}")
        _check_reach_times(labelled, observations, args.reaches, args.trace)
    readings = reader.run(observations)
    estimates = [r.estimate for r in readings]
    actions = {h: [r.actions[h] for r in readings] for h in reader.classifiers}
    if args.output:
        write_estimates(args.output, estimates, actions)
    if args.record:
        from hair.record import record_trace

        record_trace(args.record, estimator.goals, observations, estimates, actions, labelled,
                     title=Path(args.trace).name)
    updates = sum(e.updated for e in estimates)
    print(f"{len(observations)} samples ({hands}), {updates} updates, goals {list(estimator.goal_ids)}, "
          f"preset {args.preset}")
    print_segments(estimates)
    print_actions(actions)
    if labelled is not None:
        _print_scores(score_reaches([e.t for e in estimates], [e.state for e in estimates], labelled,
                                    hands=[o.hand for o in observations],
                                    goals=np.array([g.position for g in estimator.goals]).reshape(-1, 3)))
    written = [p for p in (args.output, args.record) if p]
    if written:
        print(f"wrote {', '.join(written)}")
    return 0


def _print_scores(scored: list[dict]) -> None:
    """Per labelled reach and overall: final estimate, lock fraction, wrong commit (docs/design.md)."""
    from hair.estimation.metrics import reach_metrics

    print("reaches, from their onset (final estimate, lock fraction, wrong commit):")
    for r in scored:
        print(f"  {r.get('t_onset', r['t_start']):7.3f} - {r['t_end']:7.3f} s  {r['goal']:<12} final {r['final_estimate']!s:<12} "
              f"lock {r['lock_fraction']:.3f}  {'WRONG COMMIT' if r['wrong_commit'] else 'no wrong commit'}")
    if scored:
        m = reach_metrics(scored)
        print(f"  {len(scored)} reaches: final accuracy {m['final_accuracy']:.3f}, median lock fraction "
              f"{m['median_lock_fraction']:.3f}, wrong commits {m['wrong_commits']:.3f}")


def _check_reach_times(labelled, observations, reaches_path: str, trace_path: str) -> None:
    """A reach with no trace sample in it would score as a miss: none in any (a reaches file on another
    clock) is an error, some is a warning naming them."""
    times = [o.t for o in observations]
    lo, hi = times[0], times[-1]
    outside = [r for r in labelled if not any(r.t_start - 1e-9 <= t <= r.t_end + 1e-9 for t in times)]
    if outside and len(outside) == len(labelled):
        raise InvalidInputError(f"{reaches_path}: no reach has a sample of {trace_path} in it (the trace spans "
                                f"{lo:g}-{hi:g} s; the reaches {labelled[0].t_start:g}-{labelled[-1].t_end:g} s): "
                                "another clock?")
    for r in outside:
        print(f"warning: {reaches_path}: reach {r.t_start:g}-{r.t_end:g} s ({r.goal}) has no sample of the trace "
              f"({lo:g}-{hi:g} s); it scores as a miss", file=sys.stderr)


def _estimate_live(estimator, args: argparse.Namespace) -> int:
    """``hair estimate -``: live rows from stdin, each estimate row out at once (``hair.live.stream``), to ``-o``
    or stdout; the timeline goes to stderr when the stream ends (or stops at a malformed row); with
    ``--record``, the session is recorded as it arrives."""
    from hair.live.stream import stream_estimates

    out = open(args.output, "w", newline="") if args.output else sys.stdout  # noqa: SIM115
    estimates, actions = [], {}
    recorder = None
    if args.record:  # written as the samples arrive; closed however the stream ends
        from hair.record import LiveTraceRecorder

        recorder = LiveTraceRecorder(args.record, estimator.goals, estimator.labels)
    try:
        stream_estimates(sys.stdin, estimator, out, "<stdin>", estimates, actions, bad_rows(args),
                         None if recorder is None else recorder.add)
    finally:
        if out is not sys.stdout:
            out.close()
        if recorder is not None:
            recorder.close()
            print(f"recorded {recorder.samples} samples to {args.record}", file=sys.stderr)
        print(f"{len(estimates)} samples, {sum(e.updated for e in estimates)} updates, goals "
              f"{list(estimator.goal_ids)}, preset {args.preset}", file=sys.stderr)
        print_segments(estimates, file=sys.stderr)
        print_actions(actions, file=sys.stderr)
    return 0


def add_parser(sub) -> None:
    """The ``estimate`` command's flags."""
    est = sub.add_parser("estimate", help="replay an HMD trace through the goal estimator")
    est.add_argument("trace", help="trace CSV (see hair.formats.trace), or - to read a live stream of rows from stdin "
                                   "and write each sample's estimate as it arrives")
    est.add_argument("--goals", required=True, help="goals file (.json or .toml)")
    est.add_argument("--preset", default="hair", help="estimator preset: hair (default) or paper")
    est.add_argument("--gaze", choices=("head", "eyes"), default="head",
                     help="the gaze: the HMD's forward axis (default, as the paper) or the trace's eye-gaze ray")
    est.add_argument("--param", action="append", metavar="K=V", help="override one estimator parameter")
    est.add_argument("--reaches", help="a reaches file (t_start,t_end,goal rows) to score the replay against: "
                                       "final estimate, lock fraction and wrong commit per reach")
    est.add_argument("-o", "--output", help="write per-sample probabilities and state to this CSV")
    est.add_argument("--adapt", action="store_true",
                     help="the estimator calibrates itself while it runs: re-tuned between reaches on the reaches it "
                          "saw end at a goal, a change taken only where it wins held out (docs/calibration.md); the "
                          "table's params column counts the changes in force")
    est.add_argument("--adapt-save", metavar="FILE", help="with --adapt: write the adapted preset (.toml)")
    est.add_argument("--skip-bad-rows", action="store_true",
                     help="report a malformed trace row on stderr and go on without it (default: stop there; a "
                          "bad header always stops)")
    est.add_argument("--record", metavar="RRD", help="write a Rerun recording of the replay (what the HMD saw, the "
                                                     "estimate, the labelled reaches) for `hair view` and `hair plot`")
    est.set_defaults(func=cmd_estimate, outputs=[("output", "file", "-o"), ("record", ".rrd", "--record"),
                                                 ("adapt_save", ".toml", "--adapt-save")])
