"""The ``hair`` command."""

from __future__ import annotations

import argparse
import math
import os
import signal
import sys
import threading
import warnings
from collections.abc import Sequence
from pathlib import Path

from hair.errors import HairError, InvalidInputError
from hair.human_model import HUMANS
from hair.outputs import atomic_write_text, check_output_dir, check_output_file, prepare_run_dir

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


def _print_segments(estimates, file=None) -> None:
    """The estimate timeline as segments, with each segment's peak probability (and, for two-hand
    estimates, the hands it came from)."""
    from hair.estimation.metrics import estimate_segments

    k = 0
    for seg in estimate_segments(estimates):
        peak = 0.0
        hands: list[str] = []
        while k < len(estimates) and estimates[k].t <= seg.t_end and (estimates[k].state == seg.state or peak == 0.0):
            peak = max(peak, estimates[k].prob(seg.state))
            if estimates[k].hand is not None and (not hands or hands[-1] != estimates[k].hand):
                hands.append(estimates[k].hand)
            k += 1
        by = f", {' then '.join(hands)} hand" if hands else ""
        print(f"  {seg.t_start:7.3f} - {seg.t_end:7.3f} s  {seg.state:<12} (peak p {peak:.2f}{by})", file=file)


def _cmd_estimate(args: argparse.Namespace) -> int:
    from hair.estimation import GoalEstimator, TwoHandEstimator
    from hair.estimation.metrics import score_reaches
    from hair.trace import read_goals, read_reaches, read_trace, write_estimates

    goals = read_goals(args.goals)
    estimator = GoalEstimator(goals, preset=args.preset, **parse_params(args.param))
    if args.trace == "-":
        if args.reaches:
            raise InvalidInputError("--reaches scores a trace file, not a live stream (trace -)")
        return _estimate_live(estimator, args)
    observations = read_trace(args.trace, _bad_rows(args))
    hands = "both hands" if TwoHandEstimator.wanted(observations) else "one hand"
    if hands == "both hands":
        estimator = TwoHandEstimator.like(estimator)
    labelled = read_reaches(args.reaches) if args.reaches else None
    if labelled:
        unknown = sorted({r.goal for r in labelled} - set(estimator.goal_ids))
        if unknown:
            raise InvalidInputError(f"{args.reaches}: unknown goal(s) {unknown}; goals: {list(estimator.goal_ids)}")
        _check_reach_times(labelled, observations, args.reaches, args.trace)
    estimates = estimator.run(observations)
    from hair.estimation.actions import ActionClassifier

    actions = left_actions = None
    if any(o.keypoints is not None for o in observations):
        actions = ActionClassifier().run([(o.t, o.keypoints, o.head) for o in observations])
    if any(o.left_keypoints is not None for o in observations):
        left_actions = ActionClassifier(hand="left").run([(o.t, o.left_keypoints, o.head) for o in observations])
    if args.output:
        write_estimates(args.output, estimates, actions, left_actions)
    if args.record:
        from hair.record import record_trace

        record_trace(args.record, estimator.goals, observations, estimates, actions, labelled,
                     title=Path(args.trace).name, left_actions=left_actions)
    updates = sum(e.updated for e in estimates)
    print(f"{len(observations)} samples ({hands}), {updates} updates, goals {list(estimator.goal_ids)}, "
          f"preset {args.preset}")
    _print_segments(estimates)
    if actions is not None:
        _print_actions(actions, title="hand actions" if left_actions is None else "right hand actions")
    if left_actions is not None:
        _print_actions(left_actions, title="left hand actions")
    if labelled is not None:
        _print_scores(score_reaches([e.t for e in estimates], [e.state for e in estimates], labelled))
    written = [p for p in (args.output, args.record) if p]
    if written:
        print(f"wrote {', '.join(written)}")
    return 0


def _print_scores(scored: list[dict]) -> None:
    """Per labelled reach and overall: final estimate, lock fraction, wrong commit (docs/design.md)."""
    from hair.estimation.metrics import reach_metrics

    print("reaches (final estimate, lock fraction, wrong commit):")
    for r in scored:
        print(f"  {r['t_start']:7.3f} - {r['t_end']:7.3f} s  {r['goal']:<12} final {r['final_estimate']!s:<12} "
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


def _cmd_label(args: argparse.Namespace) -> int:
    from hair.bench.labels import label_reaches
    from hair.trace import read_goals, read_trace, write_reaches

    reaches = label_reaches(read_trace(args.trace), read_goals(args.goals), near_m=args.near_m, speed_on=args.speed_on)
    print(f"{len(reaches)} reaches (hand motions ending within {args.near_m} m of a goal):")
    for r in reaches:
        print(f"  {r.t_start:7.3f} - {r.t_end:7.3f} s  {r.goal}")
    if args.output:
        write_reaches(args.output, reaches)
        print(f"wrote {args.output}")
    return 0


def _print_actions(actions, file=None, title: str = "hand actions") -> None:
    from hair.estimation.metrics import state_segments

    segments = state_segments([a.t for a in actions], [a.label for a in actions])
    print(f"{title}:", file=file)
    for seg in segments:
        print(f"  {seg.t_start:7.3f} - {seg.t_end:7.3f} s  {seg.state}", file=file)


def _bad_rows(args: argparse.Namespace):
    """With ``--skip-bad-rows``: a callback that reports a malformed trace row on stderr (the estimate
    goes on without it); otherwise None, and the first malformed row stops the run."""
    if not args.skip_bad_rows:
        return None

    def report(exc: Exception) -> None:
        print(f"hair: skipped {exc}", file=sys.stderr)

    return report


def _estimate_live(estimator, args: argparse.Namespace) -> int:
    """``hair estimate -``: live rows from stdin, each estimate row out at once (``hair.live``), to ``-o``
    or stdout; the timeline goes to stderr when the stream ends (or stops at a malformed row); with
    ``--record``, the session is recorded as it arrives."""
    from hair.live import stream_estimates

    out = open(args.output, "w", newline="") if args.output else sys.stdout  # noqa: SIM115
    estimates, actions, left_actions = [], [], []
    recorder = None
    if args.record:  # written as the samples arrive; closed however the stream ends
        from hair.record import LiveTraceRecorder

        recorder = LiveTraceRecorder(args.record, estimator.goals, estimator.labels)
    try:
        stream_estimates(sys.stdin, estimator, out, "<stdin>", estimates, actions, left_actions, _bad_rows(args),
                         None if recorder is None else recorder.add)
    finally:
        if out is not sys.stdout:
            out.close()
        if recorder is not None:
            recorder.close()
            print(f"recorded {recorder.samples} samples to {args.record}", file=sys.stderr)
        print(f"{len(estimates)} samples, {sum(e.updated for e in estimates)} updates, goals "
              f"{list(estimator.goal_ids)}, preset {args.preset}", file=sys.stderr)
        _print_segments(estimates, file=sys.stderr)
        if actions:
            _print_actions(actions, file=sys.stderr, title="right hand actions" if left_actions else "hand actions")
        if left_actions:
            _print_actions(left_actions, file=sys.stderr, title="left hand actions")
    return 0


def _numbers(count: int, flag: str, form: str, non_negative: bool = False):
    """An argparse type: ``count`` comma-separated finite numbers (>= 0 with ``non_negative``)."""
    def parse(text: str) -> tuple[float, ...]:
        try:
            values = tuple(float(p) for p in text.split(","))
        except ValueError:
            values = ()
        if len(values) != count or not all(math.isfinite(v) and (v >= 0 or not non_negative) for v in values):
            kind = "numbers >= 0" if non_negative else "finite numbers"
            raise argparse.ArgumentTypeError(f"{flag} takes {form} ({count} {kind}), got {text!r}")
        return values
    return parse


_guess = _numbers(2, "--survey", "M,DEG", non_negative=True)


def _cmd_reference(args: argparse.Namespace) -> int:
    import json

    import numpy as np

    from hair.perception import ReferencingError, reference
    from hair.perception.io import read_cloud
    from hair.robot.surface import arm_surface
    from hair.robot.ur5 import HOME_QPOS

    cloud = read_cloud(args.cloud)
    x, y, z, yaw = args.guess
    c, s = math.cos(math.radians(yaw)), math.sin(math.radians(yaw))
    guess = np.array([[c, -s, 0.0, x], [s, c, 0.0, y], [0.0, 0.0, 1.0, z], [0.0, 0.0, 0.0, 1.0]])
    model = arm_surface(HOME_QPOS if args.joints is None else args.joints)
    try:
        fit = reference(cloud, model, guess, margin=args.margin, inlier_m=args.inlier_m, max_turn_deg=args.max_turn_deg)
        status = 0
    except ReferencingError as exc:
        print(f"error: {exc}", file=sys.stderr)
        if exc.result is None:
            return 1
        fit, status = exc.result, 1
    T = fit.T_cloud_base
    out = {"status": "ok" if status == 0 else "failed", "cloud": str(args.cloud), "points": len(cloud),
           "T_cloud_base": T.tolist(), "fitness": fit.fitness, "rmse_m": fit.rmse_m, "inliers": fit.inliers,
           "correction_m": fit.correction_m, "correction_deg": math.degrees(fit.correction_rad)}
    yaw_out = math.degrees(math.atan2(T[1, 0], T[0, 0]))
    print(f"base at ({T[0, 3]:.4f}, {T[1, 3]:.4f}, {T[2, 3]:.4f}) m, heading {yaw_out:.2f} deg; fitness {fit.fitness:.3f}, "
          f"rmse {fit.rmse_m * 1000:.1f} mm; moved the guess by {fit.correction_m * 100:.1f} cm / "
          f"{math.degrees(fit.correction_rad):.1f} deg")
    if args.output:
        Path(args.output).parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(args.output, json.dumps(out, indent=2) + "\n")
        print(f"wrote {args.output}")
    if args.rrd:
        from hair.record import Recorder

        recorder = Recorder(args.rrd)
        recorder.referencing(cloud, model, guess, T)
        recorder.close()
        print(f"wrote {args.rrd}")
    return status


def _cmd_detect(args: argparse.Namespace) -> int:
    from hair.perception import detect_goals
    from hair.perception.io import read_image, read_pose
    from hair.sim.layout import load_layout
    from hair.survey import goal_specs
    from hair.trace import write_goals
    from hair.types import Intrinsics

    layout = load_layout(args.layout)
    rgb = read_image(args.rgb, "rgb")
    depth = read_image(args.depth, "depth", scale=args.depth_scale)
    if rgb.ndim != 3 or rgb.shape[2] != 3 or depth.shape != rgb.shape[:2]:
        raise InvalidInputError(f"--rgb must be (h, w, 3) and --depth (h, w) of the same size, got {rgb.shape} "
                                f"and {depth.shape}")
    fx, fy, cx, cy = args.intrinsics
    intrinsics = Intrinsics(rgb.shape[1], rgb.shape[0], fx, fy, cx, cy)
    pose = read_pose(args.pose)
    found = detect_goals(rgb, depth, intrinsics, pose, goal_specs(layout))
    goals = [found[o.name].goal for o in layout.objects if o.name in found]
    for g in goals:
        print(f"  {g.id:16s} ({g.position[0]:.4f}, {g.position[1]:.4f}, {g.position[2]:.4f}) m, "
              f"{found[g.id].pixels} px")
    write_goals(args.output, goals)
    print(f"wrote {len(goals)} goal(s) to {args.output}")
    missing = [o.name for o in layout.objects if o.name not in found]
    if missing:
        print(f"error: not seen: {missing}", file=sys.stderr)
        return 1
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    from hair.estimation import resolve_params
    from hair.record import RecordConfig, check_reachable, grpc_url
    from hair.runner import run_scenario
    from hair.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    if args.connect is not None:
        check_reachable(grpc_url(args.connect))  # fail on a malformed or dead address before running
    if args.spawn and _no_display():
        raise InvalidInputError(f"{_NO_DISPLAY} for --spawn's viewer: run without it (the run is recorded) and "
                                f"`hair view DIR --web`, or stream to a viewer elsewhere with --connect")
    params = parse_params(args.param)
    resolve_params(args.preset, **params)  # fail on a bad preset or parameter before running
    record_config = RecordConfig(images_hz=args.images_hz)
    survey = None
    if args.survey is not None:
        from hair.survey import SurveyConfig

        survey = SurveyConfig(guess_m=args.survey[0], guess_deg=args.survey[1])
    # The default folder is the tool's own (runs/SCENARIO): a rerun replaces it. A folder the user named is
    # theirs: another run's files in it are refused unless --force.
    out = prepare_run_dir(Path(args.out) if args.out else Path("runs") / scenario.name, "--out",
                          force=args.force or not args.out)
    print(f"running {scenario.name} (seed {args.seed}, preset {args.preset}"
          + (f", {args.human} human" if args.human else "") + f") -> {out}")
    try:
        result = run_scenario(scenario, seed=args.seed, preset=args.preset, params=params, out=out,
                              progress=not args.quiet and sys.stderr.isatty(), record=not args.no_record,
                              record_config=record_config, spawn=args.spawn, pace=args.pace,
                              connect=args.connect, survey=survey, human=args.human)
    except KeyboardInterrupt:
        print(f"interrupted; wrote what ran so far to {out}", file=sys.stderr)
        return 130
    s = result.summary
    print(f"  {s['sim_time_s']:.2f} s simulated in {s['wall_time_s']:.2f} s ({s['real_time_factor']}x real time)")
    for t0, t1, state in long_segments(s["states"], args.min_segment):
        print(f"  {t0:7.3f} - {t1:7.3f} s  {state}")
    m = s["metrics"]
    if s["reaches"]:
        print(f"  reaches: final accuracy {m['final_accuracy']:.2f}, median lock fraction "
              f"{m['median_lock_fraction']:.2f}, wrong commits {m['wrong_commits']:.2f}")
    written = ["summary.json", "estimates.csv", "trace.csv", "goals.json", "reaches.csv"]
    written += (["cue.wav"] if (out / "cue.wav").exists() and "robot" in s else []) + (["recording.rrd"] if "recording" in s else [])
    print(f"wrote {', '.join(str(out / w) for w in written)}")
    if "survey" in s:
        v = s["survey"]
        print(f"  survey: arm referenced to {v['base_error_m'] * 1000:.1f} mm / {v['base_error_deg']:.2f} deg from a guess "
              f"off by {v['guess_error_m'] * 100:.0f} cm / {v['guess_error_deg']:.0f} deg; goals detected within "
              f"{v['max_goal_error_m'] * 1000:.1f} mm")
    if "robot" in s:
        r = s["robot"]
        print(f"  robot ({r['behaviour']}): {r['conflicts']} conflicts, goals {r['goals_chosen']}, "
              f"abandoned {[a['goal'] for a in r['abandoned']]}")
        if r.get("gesture_stops"):
            rest = ", ".join("never" if x is None else f"{x:.2f} s" for x in r["gesture_stop_latency_s"])
            print(f"  stop gestures or flinches at {', '.join(f'{t:.2f}' for t in r['gesture_stops'])} s; arm at rest after {rest}")
    if s.get("action_accuracy") is not None:
        print(f"  hand actions: {s['action_accuracy']:.1%} of samples with a held pose named right"
              + (f" (left hand: {s['left_action_accuracy']:.1%})" if s.get("left_action_accuracy") is not None else ""))
    return 0


_NO_DISPLAY = "no display here (DISPLAY and WAYLAND_DISPLAY are unset)"


def _no_display() -> bool:
    """Whether a native viewer window cannot open here (Linux without X11 or Wayland)."""
    return sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def _check_port_free(host: str, port: int) -> None:
    """Refuse a port something already listens on (e.g. a viewer left running), rather than say we serve
    and then exit."""
    import socket

    if port == 0:
        return
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except socket.gaierror as exc:
        raise InvalidInputError(f"--bind {host}: not an address here ({exc})") from None
    family, kind, _, _, address = infos[0]
    with socket.socket(family, kind) as sock:
        try:
            sock.bind(address)
        except OSError:
            raise InvalidInputError(f"port {port} on {host} is in use (another viewer still serving? `hair view` "
                                    "stops its own on Ctrl-C or SIGTERM); give another with --web-port/--port") from None


def _cmd_view(args: argparse.Namespace) -> int:
    import shutil
    import signal
    import subprocess

    path = Path(args.path)
    if path.is_dir():
        path = path / "recording.rrd"
    if not path.is_file():
        raise InvalidInputError(f"no recording at {path}")
    viewer = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    if not Path(viewer).exists():
        raise InvalidInputError("the Rerun viewer (the `rerun` command of rerun-sdk) is not installed")
    if not args.web and _no_display():
        raise InvalidInputError(f"{_NO_DISPLAY} for the native viewer: "
                                f"`hair view {args.path} --web` serves it to a browser instead (e.g. through an ssh "
                                f"tunnel), or copy {path} to a machine with a display and run `rerun {path.name}` there")
    command = [viewer, str(path)]
    if args.web:  # no display needed here: the viewer runs in a browser, e.g. through an ssh tunnel
        for name in ("web_port", "port"):
            value = getattr(args, name)
            if not 0 <= value < 65536:
                raise InvalidInputError(f"--{name.replace('_', '-')} must lie in 0..65535, got {value}")
        for port in (args.web_port, args.port):
            _check_port_free(args.bind, port)
        command += ["--web-viewer", "--web-viewer-port", str(args.web_port), "--port", str(args.port),
                    "--bind", args.bind]
        print(f"serving the web viewer at http://{args.bind}:{args.web_port} (Ctrl-C stops it)", flush=True)
    # Its own process group: the `rerun` command is a launcher whose viewer process would outlive it.
    posix = hasattr(os, "killpg")
    viewer_proc = subprocess.Popen(command, start_new_session=posix)
    try:
        return viewer_proc.wait()
    except KeyboardInterrupt:  # stop the viewer with us, not leave it serving
        for sig in (signal.SIGTERM, signal.SIGKILL if posix else signal.SIGTERM):
            if posix:
                os.killpg(viewer_proc.pid, sig)
            else:
                viewer_proc.terminate()
            try:
                viewer_proc.wait(timeout=10)
                break
            except subprocess.TimeoutExpired:
                continue
        return 130


def _cmd_plot(args: argparse.Namespace) -> int:
    from hair.plot import plot_recordings

    paths = [Path(p) / "recording.rrd" if Path(p).is_dir() else Path(p) for p in args.recordings]
    out = plot_recordings(paths, args.output, titles=args.title)
    print(f"wrote {out}")
    return 0


def long_segments(states: list, min_segment: float) -> list:
    """The ``[t_start, t_end, state]`` rows lasting at least ``min_segment`` seconds. The summary's times
    are rounded to the millisecond, so 4.717 - 4.617 is a hair under 0.1: compare at that precision."""
    return [row for row in states if round(row[1] - row[0], 6) >= min_segment]


def _cmd_list(args: argparse.Namespace) -> int:
    from hair.scenario import load_scenario, scenario_names

    names = scenario_names()
    width = max((len(n) for n in names), default=0)
    for name in names:
        print(f"{name:<{width}}  {load_scenario(name).summary_line}")
    return 0


def _cmd_bench_quality(args: argparse.Namespace) -> int:
    from hair.bench.quality import (
        MEASURES,
        MIN_REACHES,
        best_threshold,
        evaluate,
        head_to_head,
        interval_verdict,
        label,
        paired_bootstrap,
        plot_summary,
        plot_tradeoff,
        resolve,
        summarise,
        variant,
        write_csv,
    )
    from hair.bench.reaches import parse_seeds

    entries = resolve([n.strip() for n in args.estimators.split(",")] if args.estimators else None)
    entries += [variant(v) for v in args.variant or ()]
    names = [e.name for e in entries]
    if len(set(names)) != len(names):
        raise InvalidInputError(f"estimator names must differ, got {names}")
    reaches, tag = _bench_reaches(args)
    if args.sessions:
        title = f"{len(args.sessions)} recorded session folder(s)" + (" and the reach suite" if args.suite else "") \
            + f", {len(reaches)} reaches"
        print(f"{len(reaches)} reaches of {len(args.sessions)} session folder(s)" + (" and the reach suite, pooled and "
              "by source" if args.suite else "") + f"; estimators {[e.name for e in entries]}")
    else:
        seeds = parse_seeds(args.seed)
        title = f"reach suite, {args.split} half, {len(reaches)} reaches"
        if len(seeds) > 1:
            title += f" (suite seeds {', '.join(map(str, seeds))})"
        print(f"{len(reaches)} reaches ({args.split}), suite seed(s) {args.seed}; estimators {[e.name for e in entries]}")
    groups = tuple(dict.fromkeys(g for r in reaches for g in r.condition.groups()))  # every source's
    rows = evaluate(reaches, entries, progress=not args.quiet and sys.stderr.isatty(), jobs=args.jobs)
    overall = summarise(rows)
    print(f"\n{'estimator':<24}{'final acc':>10}{'median lock':>13}{'wrong':>8}{'mean lock':>11}")
    for r in overall:
        print(f"{r['estimator']:<24}{r['final_accuracy']:>10.3f}{r['median_lock_fraction']:>13.3f}"
              f"{r['wrong_commits']:>8.3f}{r['mean_lock_fraction']:>11.3f}")
    best = best_threshold(overall)
    keep = {r["estimator"] for r in best.values()}
    by_group = [r for g in groups for r in summarise([x for x in rows if label(x) in keep], by=g)]
    for g in groups:
        print(f"\nby {g} (peers at their best threshold): final acc / median lock / wrong")
        values = sorted({r["group"] for r in by_group if r["group"] in {x[g] for x in rows if g in x}})
        width = max([20, *(len(v) + 2 for v in values)])
        print(f"{'':<24}" + "".join(f"{v:>{width}}" for v in values))
        for name in sorted(keep):
            cells = {r["group"]: r for r in by_group if r["estimator"] == name and r["group"] in values}
            print(f"{name:<24}" + "".join(
                f"{cells[v]['final_accuracy']:>{width - 12}.2f}/{cells[v]['median_lock_fraction']:.2f}/"
                f"{cells[v]['wrong_commits']:.2f}" if v in cells else f"{'':>{width}}" for v in values))
    verdict_rows = []
    if "hair" in best and len(best) > 1:
        print("\nhair against each estimator at its best threshold (accuracy / lock / wrong):")
        for other, verdicts in head_to_head(overall).items():
            # How sure each verdict is: the 95% paired-bootstrap interval of hair - other on the same reaches.
            intervals = {k: paired_bootstrap(rows, "hair", other, k)[1:] for k in verdicts}
            sure = {k: interval_verdict(*intervals[k], dict(MEASURES)[k], len(reaches)) != "within noise" for k in verdicts}
            mine, theirs = best["hair"], best[other.split("@")[0]]
            verdict_rows += [{"estimator": "hair", "against": other, "measure": k, "hair": mine[k], "other": theirs[k],
                              "verdict": v, "interval_low": intervals[k][0], "interval_high": intervals[k][1],
                              "significant": sure[k]} for k, v in verdicts.items()]
            worse = [k for k, v in verdicts.items() if v not in ("better", "best")]
            at_best = [k for k, v in verdicts.items() if v == "best"]
            if worse:
                tail = "not better on " + ", ".join(
                    f"{k} ({verdicts[k]}: {mine[k]:.3f} vs {theirs[k]:.3f}, difference 95% interval "
                    f"[{intervals[k][0]:+.3f}, {intervals[k][1]:+.3f}]: {'significant' if sure[k] else 'within noise'})"
                    for k in worse)
            elif at_best:
                tail = ("better on " + ", ".join(k for k in verdicts if k not in at_best) + ", and as good as can be on "
                        + ", ".join(f"{k} ({mine[k]:.3f} each)" for k in at_best))
            else:
                tail = "better on all three"
            print(f"  vs {other:<22} " + " / ".join(v + "*" * sure[k] for k, v in verdicts.items()) + f"  -> {tail}")
        print("  (*: significant, the 95% paired-bootstrap interval of the difference over the reaches excludes 0;\n"
              f"   otherwise the reaches cannot tell the two apart on that measure; never with under {MIN_REACHES} reaches)")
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


def _bench_reaches(args: argparse.Namespace):
    """The reaches ``hair bench quality`` scores for these arguments, and the tag of its file names."""
    from hair.bench.reaches import make_suites, parse_seeds
    from hair.bench.sessions import load_sessions

    seeds = parse_seeds(args.seed)
    tag = args.split + ("_seeds" + "-".join(map(str, seeds)) if len(seeds) > 1 else "")
    if args.human != "measured":
        tag += f"_{args.human}"
    suite = (make_suites(args.n, seeds, None if args.split == "all" else args.split, args.human)
             if args.suite or not args.sessions else [])
    if args.sessions:
        return load_sessions(args.sessions) + suite, "sessions" + (f"_and_{tag}" if suite else "")
    return suite, tag


def _cmd_bench_reach(args: argparse.Namespace) -> int:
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
    parser.add_argument("--suite", action="store_true",
                        help="with --sessions: score the reach suite too, reported by source and pooled")
    parser.add_argument("--human", choices=sorted(HUMANS), default="measured",
                        help="the reach suite's worker: measured on real people (default) or ideal (the model "
                             "of the earlier figures)")
    parser.add_argument("--n", type=int, default=1200, help="reaches generated before the split (default 1200)")
    parser.add_argument("--seed", default="0", help="suite seed, or several pooled: 0,1,2,3 or 0-3 (default 0)")


def _version() -> str:
    from hair import __version__

    return __version__


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="hair", description=__doc__)
    parser.add_argument("--version", action="version", version=f"hair {_version()}")
    sub = parser.add_subparsers(dest="command", required=True)
    est = sub.add_parser("estimate", help="replay an HMD trace through the goal estimator")
    est.add_argument("trace", help="trace CSV (see hair.trace), or - to read a live stream of rows from stdin "
                                   "and write each sample's estimate as it arrives")
    est.add_argument("--goals", required=True, help="goals file (.json or .toml)")
    est.add_argument("--preset", default="hair", help="estimator preset: hair (default) or paper")
    est.add_argument("--param", action="append", metavar="K=V", help="override one estimator parameter")
    est.add_argument("--reaches", help="a reaches file (t_start,t_end,goal rows) to score the replay against: "
                                       "final estimate, lock fraction and wrong commit per reach")
    est.add_argument("-o", "--output", help="write per-sample probabilities and state to this CSV")
    est.add_argument("--skip-bad-rows", action="store_true",
                     help="report a malformed trace row on stderr and go on without it (default: stop there; a "
                          "bad header always stops)")
    est.add_argument("--record", metavar="RRD", help="write a Rerun recording of the replay (what the HMD saw, the "
                                                     "estimate, the labelled reaches) for `hair view` and `hair plot`")
    est.set_defaults(func=_cmd_estimate, outputs=[("output", "file", "-o"), ("record", ".rrd", "--record")])

    lab = sub.add_parser("label", help="label the reaches of a trace from the hand's motion (a reaches file)")
    lab.add_argument("trace", help="trace CSV (see hair.trace)")
    lab.add_argument("--goals", required=True, help="goals file (.json or .toml)")
    lab.add_argument("--near-m", type=float, default=0.05,
                     help="a motion ending within this distance of a goal is a reach to it [m] (default 0.05)")
    lab.add_argument("--speed-on", type=float, default=0.15,
                     help="the hand moves while faster than this [m/s] (default 0.15)")
    lab.add_argument("-o", "--output", help="write the reaches file (t_start,t_end,goal) here")
    lab.set_defaults(func=_cmd_label, outputs=[("output", "file", "-o")])

    run = sub.add_parser("run", help="run a scenario headless and write its summary")
    run.add_argument("scenario", help="scenario name (see `hair list`) or path to a scenario file")
    run.add_argument("--seed", type=int, default=0, help="seed of every random draw (default 0)")
    run.add_argument("--out", help="output folder (default runs/SCENARIO)")
    run.add_argument("--human", choices=sorted(HUMANS), default=None,
                     help="how the worker moves: ideal (the scripted paths exactly) or measured (as real people "
                          "reach; see docs/real_motion.md); default: the scenario's (ideal for the paper's tests)")
    run.add_argument("--force", action="store_true",
                     help="clear the --out folder of an earlier run's files first (without it, such a folder is refused; "
                          "the default runs/SCENARIO is always replaced)")
    run.add_argument("--preset", default="hair", help="estimator preset: hair (default) or paper")
    run.add_argument("--param", action="append", metavar="K=V", help="override one estimator parameter")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.add_argument("--min-segment", type=float, default=0.1, metavar="S",
                     help="print state segments at least this long [s] (default 0.1; all are in summary.json)")
    run.add_argument("--no-record", action="store_true", help="do not write recording.rrd")
    run.add_argument("--images-hz", type=float, default=10.0, metavar="HZ",
                     help="rate of the HMD's rendered view in the recording (default 10; 0: off)")
    run.add_argument("--spawn", action="store_true", help="stream the run to a spawned Rerun viewer")
    run.add_argument("--connect", metavar="URL|PORT", default=None,
                     help="stream the run to a running Rerun viewer or `rerun --save` server "
                          "(e.g. rerun+http://127.0.0.1:9876/proxy, or a local port)")
    run.add_argument("--survey", nargs="?", const="0.05,5", default=None, type=_guess, metavar="M,DEG",
                     help="survey the cell first (reference the arm, detect the goals) and run on what the HMD "
                          "perceived; the user's guess of the arm is off by M metres and DEG degrees (default 0.05,5)")
    run.add_argument("--pace", type=float, metavar="X",
                     help="run at most X times faster than real time (1: real time, to watch with --spawn)")
    run.set_defaults(func=_cmd_run)

    view = sub.add_parser("view", help="open a recording (or a run folder) in the Rerun viewer")
    view.add_argument("path")
    view.add_argument("--web", action="store_true",
                      help="serve the viewer to a browser over HTTP instead of opening a window (headless machines)")
    view.add_argument("--web-port", type=int, default=9090, help="HTTP port of the web viewer (default 9090)")
    view.add_argument("--port", type=int, default=9876, help="gRPC port the web viewer reads from (default 9876)")
    view.add_argument("--bind", default="127.0.0.1",
                      help="address the web viewer listens on (default 127.0.0.1, this machine only; 0.0.0.0 for "
                           "every interface)")
    view.set_defaults(func=_cmd_view)

    plot = sub.add_parser("plot", help="draw the probability plot of one or more recordings")
    plot.add_argument("recordings", nargs="+", help="recording.rrd files or run folders")
    plot.add_argument("-o", "--output", required=True, help="figure file (.png, .svg, .pdf)")
    plot.add_argument("--title", action="append", help="panel title (once per recording)")
    plot.set_defaults(func=_cmd_plot, outputs=[("output", "image", "-o")])

    bench = sub.add_parser("bench", help="benchmarks")
    bench_sub = bench.add_subparsers(dest="bench", required=True)
    quality = bench_sub.add_parser("quality", help="estimators side by side on the reach suite")
    _reach_arguments(quality)
    quality.add_argument("--estimators", help="comma-separated names (default: all)")
    quality.add_argument("--variant", action="append", metavar="NAME=BASE[:K=V,...]",
                         help="also an estimator BASE with these parameters, under NAME (repeatable), e.g. "
                              "fast=hair:commit=0.7,kappa_gaze=300")
    quality.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                         help="worker processes (default: one per core; the figures do not depend on it)")
    quality.add_argument("--out", default="runs/bench", help="folder for the CSV and the chart")
    quality.add_argument("--quiet", action="store_true")
    quality.set_defaults(func=_cmd_bench_quality, outputs=[("out", "dir", "--out")])
    reach = bench_sub.add_parser("reach", help="draw the estimators' probabilities over one reach of the benchmark")
    reach.add_argument("index", type=int, help="the reach's index (column reach of quality_<split>_reaches.csv)")
    _reach_arguments(reach)
    reach.add_argument("--estimators", default="hair,angle_filter_gaze,cost_inference",
                       help="comma-separated names (default: hair,angle_filter_gaze,cost_inference)")
    reach.add_argument("-o", help="figure file (.png, .svg, .pdf; default runs/bench/reach_<split>_<index>.png)")
    reach.set_defaults(func=_cmd_bench_reach, outputs=[("o", "image", "-o")])

    ref = sub.add_parser("reference", help="reference the arm in an HMD point cloud from a rough guess")
    ref.add_argument("cloud", help="the HMD's point cloud (.ply, .npy, .csv/.xyz/.txt; metres, z up)")
    ref.add_argument("--guess", required=True, type=_numbers(4, "--guess", "X,Y,Z,YAW_DEG"), metavar="X,Y,Z,YAW_DEG",
                     help="the user's guess of the arm's base in the cloud's frame: position [m] and heading [deg]")
    ref.add_argument("--joints", type=_numbers(6, "--joints", "Q1,...,Q6"), metavar="Q1,...,Q6",
                     help="the arm's joint angles [rad] when the cloud was taken (default: home)")
    ref.add_argument("--margin", type=float, default=0.12, help="crop radius around the guessed arm [m] (default 0.12)")
    ref.add_argument("--inlier-m", type=float, default=0.01,
                     help="a point within this distance of the arm fits [m] (default 0.01; about 2.5 x the sensor's noise)")
    ref.add_argument("--max-turn-deg", type=float, default=90.0,
                     help="refuse a fit turned further than this from the guessed heading [deg] (default 90: the arm "
                          "is nearly symmetric about its vertical axis)")
    ref.add_argument("--rrd", help="also record the cloud and the arm at the guess and as referenced to this .rrd")
    ref.add_argument("-o", "--output", help="write the result (T_cloud_base and fit figures) to this JSON file")
    ref.set_defaults(func=_cmd_reference, outputs=[("output", "file", "-o"), ("rrd", ".rrd", "--rrd")])

    det = sub.add_parser("detect", help="detect the goal objects in an RGB-D frame and write a goals file")
    det.add_argument("--rgb", required=True, help="colour image (.png, .jpg or an (h, w, 3) uint8 .npy)")
    det.add_argument("--depth", required=True, help="depth registered to it: .npy in metres, or a 16-bit .png")
    det.add_argument("--depth-scale", type=float, default=0.001,
                     help="metres per unit of a .png depth image (default 0.001: millimetres)")
    det.add_argument("--intrinsics", required=True, type=_numbers(4, "--intrinsics", "FX,FY,CX,CY"),
                     metavar="FX,FY,CX,CY", help="pinhole intrinsics in pixels (OpenCV axes)")
    det.add_argument("--pose", required=True,
                     help="JSON file with the camera's 4x4 pose (T_world_camera, OpenCV axes) in the HMD's "
                          "gravity-aligned world frame (z up: objects' tops are found along it)")
    det.add_argument("--layout", required=True,
                     help="the goal objects to look for: a layout name (see scenes/layouts) or a layout .json")
    det.add_argument("-o", "--output", required=True, help="goals file to write (.json), for hair estimate --goals")
    det.set_defaults(func=_cmd_detect, outputs=[("output", "file", "-o")])

    from hair.importers.command import add_import_parser

    add_import_parser(sub)
    lst = sub.add_parser("list", help="list the scenarios")
    lst.set_defaults(func=_cmd_list)
    return parser


_IMAGES = (".png", ".svg", ".pdf", ".jpg", ".jpeg")


def check_outputs(args: argparse.Namespace) -> None:
    """Refuse, before any work, every output path of the command that cannot be written
    (:mod:`hair.outputs`): ``args.outputs`` lists (attribute, kind, option) with kind ``file``, ``image``,
    ``dir`` or a file suffix such as ``.rrd``."""
    for attr, kind, option in getattr(args, "outputs", ()):
        value = getattr(args, attr, None)
        if not value or value == "-":
            continue
        if kind == "dir":
            check_output_dir(value, option)
        else:
            check_output_file(value, option, _IMAGES if kind == "image" else None if kind == "file" else (kind,))


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Warnings as one line on stderr (``warning: ...``), not Python's two with a source line."""
    print(f"warning: {message}", file=sys.stderr)


def _terminate(signum, frame) -> None:
    """SIGTERM (``timeout``, a scheduler, ``kill``) ends a command as Ctrl-C does: summaries written and
    marked interrupted, recordings closed, children ended."""
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _terminate)
    warnings.showwarning = _show_warning
    try:
        check_outputs(args)
        return int(args.func(args))
    except HairError as exc:
        print(f"hair: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # the reader went away (e.g. `hair estimate ... | head`): not an error of ours
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - so the interpreter's final flush stays quiet
        return 0


if __name__ == "__main__":
    sys.exit(main())
