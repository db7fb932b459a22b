"""``hair run``: a scenario headless, its summary, trace and recording."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hair.cli.common import NO_DISPLAY, long_segments, no_display, numbers, parse_params
from hair.errors import InvalidInputError
from hair.formats.outputs import prepare_run_dir
from hair.human.model import HUMANS
from hair.robot.safety import MODES


def cmd_run(args: argparse.Namespace) -> int:
    from hair.estimation import resolve_params
    from hair.record import RecordConfig, check_reachable, grpc_url
    from hair.runner import run_scenario
    from hair.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    if args.connect is not None:
        check_reachable(grpc_url(args.connect))  # fail on a malformed or dead address before running
    if args.spawn and no_display():
        raise InvalidInputError(f"{NO_DISPLAY} for --spawn's viewer: run without it (the run is recorded) and "
                                f"`hair view DIR --web`, or stream to a viewer elsewhere with --connect")
    params = parse_params(args.param)
    resolve_params(args.preset, **params)  # fail on a bad preset or parameter before running
    if args.update and not args.check:
        raise InvalidInputError("--update needs --check GOLDEN.json (the golden file to write)")
    golden = None
    if args.check:
        from hair.formats.outputs import check_output_file
        from hair.regression.golden import read_golden

        if args.update:
            check_output_file(args.check, "--check")  # writable, before the run
        else:
            golden = read_golden(args.check)  # readable, before the run
    record_config = RecordConfig(images_hz=args.images_hz)
    survey = None
    if args.survey is not None:
        from hair.sim.survey import SurveyConfig

        survey = SurveyConfig(guess_m=args.survey[0], guess_deg=args.survey[1])
    # The default folder is the tool's own (runs/SCENARIO): a rerun replaces it. A folder the user named is
    # theirs: another run's files in it are refused unless --force.
    default = Path("runs") / scenario.name
    if not args.out and default.is_dir() and any(default.iterdir()):
        print(f"hair: replacing {default} (the default run folder; give --out DIR to keep earlier runs)",
              file=sys.stderr)
    out = prepare_run_dir(Path(args.out) if args.out else default, "--out",
                          force=args.force or not args.out)
    try:  # the line is said inside: a signal sent the moment it is read still finds the summary's guard
        print(f"running {scenario.name} (seed {args.seed}, preset {args.preset}"
              + (f", {args.human} human" if args.human else "") + f") -> {out}", flush=True)
        result = run_scenario(scenario, seed=args.seed, preset=args.preset, params=params, out=out,
                              progress=not args.quiet, record=not args.no_record,
                              record_config=record_config, spawn=args.spawn, pace=args.pace,
                              connect=args.connect, survey=survey, human=args.human, safety=args.safety)
    except KeyboardInterrupt as exc:
        if not (out / "summary.json").exists():  # interrupted before the run's own guard: say so all the same
            from hair.runner import write_setup_failure

            write_setup_failure(scenario, args.seed, out, exc)
        print(f"interrupted; wrote what ran so far to {out}", file=sys.stderr)
        return 130
    _report(result.summary, out, args.min_segment)
    status = _check(args, result, golden, out) if args.check else 0
    if args.expect:
        status = max(status, _expectations(scenario, result.summary, args.seed, args.scenario))
    return status


def _expectations(scenario, summary: dict, seed: int, given: str) -> int:
    """--expect: the scenario's expectations against the run, at the one seed it ran (said, with the
    declared seeds it did not check and how to check them all)."""
    from hair.regression.expect import check_expectations

    if scenario.expect is None:
        raise InvalidInputError(f"scenario {scenario.name} declares no expectations (Scenario(..., expect=Expect(...)))")
    others = [s for s in scenario.expect.seeds if s != seed]
    if others:
        print(f"expect: checked at seed {seed}; the scenario declares seeds {list(scenario.expect.seeds)} "
              f"(each with --seed N, or all at once: pytest --hair "
              + (given if given.endswith(".py") else f"scenarios/ -k {scenario.name}") + ")")
    return _verdict(f"expectations of {scenario.name} at seed {seed}", check_expectations(scenario.expect, summary),
                    "all met", "not met")


def _check(args: argparse.Namespace, result, golden: dict | None, out: Path) -> int:
    """--check: the run against its golden one (or, with --update, written as it)."""
    from hair.regression.golden import compare, golden_of, source_for, write_golden

    source = source_for(args.scenario, args.check) if args.update or golden is None else golden.get("source")
    now = golden_of(result, source=source, params=parse_params(args.param))
    if args.update:
        print(f"wrote the golden run {write_golden(args.check, now)}")
        if not str(args.check).endswith(".golden.json"):
            print("  note: pytest --hair DIR collects golden files named *.golden.json; this one it passes over")
        return 0
    diffs, notes = compare(golden, now)
    for note in notes:
        print(f"  note: {note}")
    if diffs:  # the figure of what moved, beside the failing run
        from hair.regression.golden_plot import plot_diff

        print(f"  the diff as a figure: {plot_diff(golden, now, out / 'diff.png')}")
    return _verdict(f"check {args.check}", diffs, "as the golden run, within tolerances", "difference(s) beyond tolerance")


def _verdict(title: str, failed: list[str], ok: str, bad: str) -> int:
    """Print a check's outcome, one line per failure; 0 when none failed, else 1."""
    if not failed:
        print(f"{title}: {ok}")
        return 0
    print(f"{title}: {len(failed)} {bad}")
    for line in failed:
        print(f"  {line}")
    return 1


def _report(s: dict, out: Path, min_segment: float) -> None:
    """The run's console report: time, the estimate's timeline, reaches, files, survey, robot, actions."""
    print(f"  {s['sim_time_s']:.2f} s simulated in {s['wall_time_s']:.2f} s ({s['real_time_factor']}x real time)")
    for t0, t1, state in long_segments(s["states"], min_segment):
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
        f = s["safety"]
        print(f"  safety ({f['mode']}): least separation {f['least_separation_m']:.3f} m, least margin "
              f"{f['least_true_margin_m']:+.3f} m, {f['violations']} violations, {f['contacts']} contacts, "
              f"{f['protective_stops']} protective stops ({f['time_stopped_s']:.1f} s), slowed {f['time_slowed_s']:.1f} s, "
              f"{f['throughput_per_min']:.1f} goals/min")
        if f.get("note"):
            print(f"    ({f['note']})")
        if r.get("gesture_stops"):
            rest = ", ".join("never" if x is None else f"{x:.2f} s" for x in r["gesture_stop_latency_s"])
            print(f"  stop gestures or flinches at {', '.join(f'{t:.2f}' for t in r['gesture_stops'])} s; arm at rest after {rest}")
    if s.get("action_accuracy") is not None:
        print(f"  hand actions: {s['action_accuracy']:.1%} of samples with a held pose named right"
              + (f" (left hand: {s['left_action_accuracy']:.1%})" if s.get("left_action_accuracy") is not None else ""))


_guess = numbers(2, "--survey", "M,DEG", non_negative=True)


def add_parser(sub) -> None:
    """The ``run`` command's flags."""
    run = sub.add_parser("run", help="run a scenario headless and write its summary")
    run.add_argument("scenario", help="scenario name (see `hair list`) or path to a scenario file")
    run.add_argument("--seed", type=int, default=0, help="seed of every random draw (default 0)")
    run.add_argument("-o", "--out", help="output folder (default runs/SCENARIO)")
    run.add_argument("--human", choices=sorted(HUMANS), default=None,
                     help="how the worker moves: ideal (the scripted paths exactly) or measured (as real people "
                          "reach; see docs/real_motion.md); default: the scenario's (ideal for the paper's tests)")
    run.add_argument("--force", action="store_true",
                     help="clear the --out folder of an earlier run's files first (without it, such a folder is refused; "
                          "the default runs/SCENARIO is always replaced)")
    run.add_argument("--safety", choices=MODES, default=None,
                     help="the safety layer's mode (ISO/TS 15066 speed and separation monitoring; docs/safety.md): "
                          "off (measure only), stop or scale; default: the scenario's")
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
    run.add_argument("--check", metavar="GOLDEN.json",
                     help="compare the run with a golden one (hair.regression.golden): exit 1 with each difference beyond its "
                          "tolerance (state segments, probabilities, reaches, robot events, safety)")
    run.add_argument("--update", action="store_true", help="with --check: write the run as the golden one instead")
    run.add_argument("--expect", action="store_true",
                     help="check the scenario's own expectations (Scenario.expect): exit 1 with each one not met")
    run.set_defaults(func=cmd_run)
