"""``hair live``: a real headset talks to HAIR over WebSocket or Lab Streaming Layer."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from hair.cli.common import NO_DISPLAY, no_display, parse_params
from hair.errors import InvalidInputError


def _calibration(path: str | None, flag: str = "--calibration") -> np.ndarray | None:
    """A 4x4 transform from a JSON file: T_cell_from_headset, or hair reference's T_cloud_base (inverted:
    the cell is the arm base's frame); for --robot-base, T_cell_base."""
    if path is None:
        return None
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise InvalidInputError(f"{flag} {path}: cannot read it ({exc.strerror or exc})") from None
    except json.JSONDecodeError as exc:
        raise InvalidInputError(f"{flag} {path}: not JSON ({exc})") from None
    if flag == "--robot-base":
        if not isinstance(data, dict) or "T_cell_base" not in data:
            raise InvalidInputError(f"{flag} {path}: needs T_cell_base (a 4x4 list)")
        return np.asarray(data["T_cell_base"], dtype=float)
    if isinstance(data, dict) and "T_cell_from_headset" in data:
        return np.asarray(data["T_cell_from_headset"], dtype=float)
    if isinstance(data, dict) and "T_cloud_base" in data:
        # hair reference gives the arm's base in the HMD's cloud; the cell is the base's frame
        return np.linalg.inv(np.asarray(data["T_cloud_base"], dtype=float))
    raise InvalidInputError(f"--calibration {path}: needs T_cell_from_headset (a 4x4 list), or hair reference's "
                            "T_cloud_base")


def cmd_live(args: argparse.Namespace) -> int:
    if getattr(args, "live_command", None) == "send":
        return _send(args)
    if getattr(args, "live_command", None) == "bridge":
        return _bridge(args)
    if getattr(args, "live_command", None) == "client":
        from hair.live.client import serve_client

        serve_client(*_host_port(args.listen, "--listen"), server=args.server)
        return 0
    if not args.goals and not args.cell:
        raise InvalidInputError("hair live needs --goals FILE (the goals, in the cell's frame) or --cell LAYOUT")
    from hair.estimation import resolve_params
    from hair.formats.trace import read_goals
    from hair.live.server import serve_lsl, serve_websocket
    from hair.live.session import LiveSession

    _check_viewer(args)
    _guard_real_arm(args)
    cell = _cell(args) if args.cell else None
    goals = read_goals(args.goals) if cell is None else _layout_goals(cell[0])
    params = parse_params(args.param)
    resolve_params(args.preset, **params)
    T = _calibration(args.calibration)
    hands = ("right", "left") if args.hands == "both" else (args.hands,)

    base = _calibration(args.robot_base, "--robot-base") if args.robot_base else None
    counter = [0]  # sessions so far (each connection is one)
    feed = []  # a guarded real arm's state from a robot bridge on /arm (made once the probe says it reads one)

    def make(probe: bool = False) -> LiveSession:
        robot = _robot(args, cell, goals, hands, base)
        folder = None
        if args.record and not probe:
            counter[0] += 1
            folder = str(Path(args.record) / f"session-{counter[0]}")
        return LiveSession(list(goals), args.preset, params, frame=args.frame, T_cell_from_headset=T, gaze=args.gaze,
                           hands=hands, robot=robot, record=folder, connect=None if probe else args.connect,
                           spawn=args.spawn and not probe, answer=args.answer_frame,
                           arm_feed=feed[0] if feed and not probe else None,
                           estimator=_adapting(args, goals, params, hands))

    probe = make(probe=True)  # every option checked before anything listens
    if getattr(probe.robot, "reads_arm", False):
        from hair.live.arm_feed import ArmFeed

        feed.append(ArmFeed())
    _warm(probe, args)
    if args.lsl:
        serve_lsl(make, args.lsl, arm_feed=feed[0] if feed else None, warm=not args.no_warm)
        return 0
    host, port_n = _host_port(args.websocket, "--websocket")

    def ready(bound: int) -> None:
        bridge = f"; a robot bridge's arm states on ws://{host}:{bound}/arm" if feed else ""
        print(f"hair live: ws://{host}:{bound}, frames as hair/schemas/hmd_frame.schema.json "
              f"({args.frame}, gaze {args.gaze}){bridge}; Ctrl-C ends", file=sys.stderr, flush=True)

    serve_websocket(make, host, port_n, ready, arm_feed=feed[0] if feed else None, warm=not args.no_warm)
    return 0


def _host_port(text: str, flag: str) -> tuple[str, int]:
    """``HOST:PORT`` (an empty host: loopback) as a host and a port number."""
    host, _, port = text.rpartition(":")
    try:
        return host or "127.0.0.1", int(port)
    except ValueError:
        raise InvalidInputError(f"{flag} takes HOST:PORT, got {text!r}") from None


def _warm(probe, args: argparse.Namespace) -> None:
    """The workcell's or the layer's kernels loaded now, by a frame to the probe session, not at a real
    session's first frame."""
    reads_arm = getattr(probe.robot, "reads_arm", False)
    if args.cell or reads_arm:
        from hair.live.cell import rest_frame
        from hair.robot.ur5 import HOME_QPOS

        frame = rest_frame() if not reads_arm else json.dumps(
            {**json.loads(rest_frame()), "arm": {"q": list(HOME_QPOS), "dq": [0.0] * 6}})
        probe.handle(frame)


def _check_viewer(args: argparse.Namespace) -> None:
    """The flags that need another: ``--arm measured`` and ``--connect``/``--spawn`` need ``--cell`` (these
    stream its workcell, to a live address or a display), ``--safety`` an arm (``--cell`` or ``--robot``)."""
    if args.arm == "measured" and not args.cell:
        raise InvalidInputError("--arm measured is the twin of a real arm: add --cell NAME (with --robot alone, "
                                "--safety MODE guards a real arm from its measured state)")
    if args.safety and not (args.cell or args.robot):
        raise InvalidInputError("--safety guards an arm: add --cell NAME (its simulated arm) or --robot BEHAVIOUR "
                                "(a real arm, from the frames' measured arm state)")
    if (args.connect is not None or args.spawn) and not args.cell:
        raise InvalidInputError("--connect and --spawn stream the workcell of --cell: add --cell NAME")
    if args.connect is not None:
        from hair.record import check_reachable, grpc_url

        check_reachable(grpc_url(args.connect))
    if args.spawn and no_display():
        raise InvalidInputError(f"{NO_DISPLAY} for --spawn's viewer: record with --record and `hair view DIR --web`, "
                                f"or stream to a viewer elsewhere with --connect")


def _adapting(args: argparse.Namespace, goals, params: dict, hands: tuple[str, ...]):
    """``--adapt``: each session's estimator re-tunes itself between reaches, in a worker thread (None
    without the flag: the preset's own)."""
    if not args.adapt:
        return None
    if hands != ("right",):
        raise InvalidInputError(f"--adapt follows the right hand alone, got --hands {args.hands}: add --hands right")
    from hair.bench.adapt import AdaptiveEstimator

    return AdaptiveEstimator(list(goals), args.preset, params, background=True)


REAL_ARM_SAFETY = "hybrid"
"""The layer a real arm runs under when ``--safety`` names none (``--robot`` alone, ``--arm measured``)."""


def _guard_real_arm(args: argparse.Namespace) -> None:
    """No real arm unguarded: ``--robot`` alone and ``--cell`` with ``--arm measured`` drive or mirror a real
    arm, which runs :data:`REAL_ARM_SAFETY` unless ``--safety`` names another mode; ``--safety off`` there
    needs ``--unguarded`` and is said in the log."""
    real = bool(args.robot and not args.cell) or bool(args.cell and args.arm == "measured")
    if args.unguarded and not (real and args.safety == "off"):
        raise InvalidInputError("--unguarded goes with --safety off on a real arm (--robot without --cell, or "
                                "--cell with --arm measured); it turns nothing off by itself")
    if not real:
        return
    if args.safety is None:
        args.safety = REAL_ARM_SAFETY
    elif args.safety == "off":
        if not args.unguarded:
            raise InvalidInputError("--safety off leaves a real arm unguarded: the layer would not stop it for the "
                                    "worker. Add --unguarded to run it so anyway (then only the robot's own safety "
                                    "configuration guards the worker), or pick stop, scale or hybrid (the default)")
        print("hair live: WARNING the real arm runs UNGUARDED (--safety off --unguarded): no protective stop or "
              "speed limit comes from this session; only the robot's own safety configuration guards the worker",
              file=sys.stderr, flush=True)


def _layout_goals(layout: str) -> list:
    from hair.sim.layout import load_layout

    return list(load_layout(layout).goals)


def _robot(args: argparse.Namespace, cell, goals, hands, base):
    """A session's arm: the workcell as the cell's twin (``--cell``), the planned intent (``--robot``), or none."""
    if cell is not None:
        from hair.live.cell import LiveCell

        return LiveCell(cell[0], cell[1], rate_hz=args.rate_hz, hands=hands, real_arm=args.arm == "measured")
    if args.robot:
        from hair.live.intent import RobotIntent
        from hair.robot.kinematics import IKError
        from hair.robot.safety import SafetyConfig
        from hair.robot.supervisor import RobotConfig

        try:
            if args.safety == "off":  # refused without --unguarded (_guard_real_arm)
                return RobotIntent(list(goals), RobotConfig(behaviour=args.robot), base)
            config = RobotConfig(behaviour=args.robot, safety=SafetyConfig(mode=args.safety))
            return RobotIntent(list(goals), config, base, guard=True, rate_hz=args.rate_hz, hands=hands)
        except IKError as exc:
            where = (f"the base of --robot-base {args.robot_base}" if args.robot_base else
                     "the cell's origin (no --robot-base given: the cell's frame is taken as the arm base's)")
            raise IKError(f"{exc}; the arm, based at {where}, cannot reach that goal: give --robot-base FILE with "
                          f"T_cell_base, the base's pose in the goals' frame") from None
    return None


def _cell(args: argparse.Namespace):
    """``--cell NAME``'s layout and arm: a scenario's (its layout, and its arm's behaviour, goals and safety),
    or a layout's with ``--robot`` (default yield), ``--arm-goals`` (default all) and ``--safety`` (scale);
    the flags override a scenario's."""
    import dataclasses

    from hair.robot.safety import SafetyConfig
    from hair.robot.supervisor import RobotConfig
    from hair.scenario import load_scenario, scenario_names

    arm_goals = tuple(g for g in args.arm_goals.split(",") if g) if args.arm_goals else None
    if args.cell in scenario_names() or args.cell.endswith(".py"):
        scenario = load_scenario(args.cell)
        if scenario.robot is None:
            raise InvalidInputError(f"--cell {args.cell}: the scenario has no arm")
        config, layout = scenario.robot, scenario.layout
    else:
        config, layout = RobotConfig(behaviour="yield", safety=SafetyConfig(mode="scale")), args.cell
    changes = {"behaviour": args.robot, "goals": arm_goals}
    config = dataclasses.replace(config, **{k: v for k, v in changes.items() if v is not None})
    if args.safety:
        config = dataclasses.replace(config, safety=dataclasses.replace(config.safety, mode=args.safety))
    return layout, config


def _send(args: argparse.Namespace) -> int:
    """``hair live send``: replay a trace as a headset to a running ``hair live``."""
    from hair.formats.trace import read_trace
    from hair.live.send import arm_frames, send_lsl, send_websocket

    trace = Path(args.trace) / "trace.csv" if Path(args.trace).is_dir() else Path(args.trace)
    observations = read_trace(trace)
    arms = None
    if args.arm:
        from hair.formats.arm_states import read_arm_states

        states = trace.parent / "arm.csv"
        if not states.is_file():
            raise InvalidInputError(f"--arm sends a run's arm.csv beside its trace, and {trace.parent} has none "
                                    f"(hair run writes it for a scenario with an arm)")
        arms = arm_frames(observations, read_arm_states(states))
    if args.lsl:
        answers, latency = send_lsl(args.lsl, observations, args.rate, arms=arms)
    else:
        answers, latency = send_websocket(f"ws://{args.websocket}", observations, args.rate, arms=arms)
    errors = [a["error"] for a in answers if "error" in a]
    ms = np.array(latency) * 1e3
    print(f"sent {len(answers)} frames, {len(errors)} answered with an error; the last state "
          f"{answers[-1].get('state') if answers else None}; sending to answer {np.median(ms):.2f} ms median, "
          f"{np.percentile(ms, 99):.2f} ms p99" if answers else "sent no frames")
    words = [a["robot"]["safety"] for a in answers if (a.get("robot") or {}).get("safety")]
    if words:  # the server guards an arm: what its safety layer said over the frames
        margins = [w["margin_m"] for w in words if w.get("margin_m") is not None]
        stops = sum(w["action"] == "stop" for w in words)
        least = f"least margin {min(margins):.3f} m" if margins else "no margin (no arm state came)"
        print(f"  the safety layer ({words[0]['mode']}): {stops} protective stop{'' if stops == 1 else 's'}, "
              f"stopped on {sum(bool(w['stopped']) for w in words)} of {len(words)} frames, {least}")
    for e in errors[:3]:
        print(f"  error: {e}", file=sys.stderr)
    return 1 if errors else 0


def _bridge(args: argparse.Namespace) -> int:
    """``hair live bridge``: replay a run's arm states as a robot bridge to a running ``hair live``."""
    from hair.formats.arm_states import read_arm_states
    from hair.live.send import send_arm_states

    path = Path(args.run) / "arm.csv" if Path(args.run).is_dir() else Path(args.run)
    replies = send_arm_states(f"ws://{args.websocket}", read_arm_states(path), args.rate)
    errors = [r["error"] for r in replies if "error" in r]
    words = [r["robot"]["safety"] for r in replies if (r.get("robot") or {}).get("safety")]
    print(f"sent {len(replies)} arm states, {len(errors)} answered with an error; "
          f"{sum(r.get('robot') is None for r in replies if 'error' not in r)} before the headset's first answer"
          + (f"; the safety layer ({words[0]['mode']}) said stopped on {sum(bool(w['stopped']) for w in words)} "
             f"of {len(words)}" if words else ""))
    for e in errors[:3]:
        print(f"  error: {e}", file=sys.stderr)
    return 1 if errors else 0


def add_parser(sub) -> None:
    """The ``live`` command's flags."""
    live = sub.add_parser("live", help="serve a real headset: HMD frames in (WebSocket or LSL), the estimate, the "
                                       "hand actions and the pointed goal out, frame by frame")
    live.add_argument("--goals", help="the goals (JSON or TOML), in the cell's frame (required to serve)")
    way = live.add_mutually_exclusive_group()
    way.add_argument("--websocket", default="127.0.0.1:8765", metavar="HOST:PORT",
                     help="listen for WebSocket connections here (default 127.0.0.1:8765; port 0: any free one)")
    way.add_argument("--lsl", metavar="NAME", help="read the LSL stream NAME (type HAIR-HMD) instead, answer on NAME-estimate")
    live.add_argument("--frame", choices=("openxr", "unity", "cell"), default="openxr",
                      help="the headset's convention when a frame does not say (default openxr)")
    live.add_argument("--answer-frame", choices=("cell", "headset"), default="cell",
                      help="the answers' positions (rays, hologram, ghost tool path) in the cell's frame (default) or "
                           "in each frame's own headset frame and space, for an app to render directly")
    live.add_argument("--calibration", metavar="FILE",
                      help="JSON with T_cell_from_headset (4x4), or hair reference's result (its T_cloud_base)")
    live.add_argument("--gaze", choices=("head", "eyes"), default="head",
                      help="the gaze: the HMD's forward axis (default, as the paper) or the frames' eye-gaze ray")
    live.add_argument("--hands", choices=("right", "left", "both"), default="both", help="the hands tracked")
    live.add_argument("--robot", choices=("yield", "assist", "ignore"),
                      help="plan the cell's arm with this behaviour and send its intent (goal, hologram, ghost "
                           "trajectory) in every answer")
    live.add_argument("--robot-base", metavar="FILE", help="with --robot: JSON with T_cell_base, the arm base's pose "
                                                          "in the cell (default: the cell is the base's frame)")
    live.add_argument("--cell", metavar="NAME",
                      help="run the MuJoCo workcell of a layout, or of a scenario (its layout and arm), as the twin "
                           "of the real cell: the worker posed from each frame, the arm (--robot, default yield) "
                           "under the safety layer, stepped to each frame's time; its goals are the estimator's")
    live.add_argument("--arm-goals", metavar="A,B,...", help="with --cell: the goals the arm works at (default: "
                                                             "the scenario's, or every goal of the layout)")
    live.add_argument("--safety", choices=("off", "stop", "scale", "hybrid"),
                      help="the safety layer's mode (ISO/TS 15066 speed and separation monitoring; hybrid adds power "
                           "and force limiting, docs/safety.md). A real arm (--robot alone, guarded from the measured "
                           "joint state each frame carries, \"arm\": q, dq, a frame without it holding a protective "
                           "stop; or --cell with --arm measured) runs hybrid by default, and off only with "
                           "--unguarded; a simulated --cell arm runs the scenario's mode, or scale")
    live.add_argument("--unguarded", action="store_true",
                      help="with --safety off on a real arm: run it without the layer (said in the log)")
    live.add_argument("--arm", choices=("simulated", "measured"), default="simulated",
                      help="with --cell: the twin's arm follows the plan (simulated), or mirrors a real arm's joint "
                           "state that each frame carries (measured: \"arm\": q, dq; the layer guards it, and a "
                           "frame without it holds a protective stop)")
    live.add_argument("--rate-hz", type=float, default=90.0, help="with --cell, or --robot and --safety: the headset's "
                                                                  "frame rate, the safety layer's period (default 90)")
    live.add_argument("--record", metavar="DIR", help="write each session as DIR/session-N/trace.csv and goals.json "
                                                      "(the cell's frame; hair estimate replays it)")
    live.add_argument("--connect", metavar="URL|PORT", help="with --cell: also stream the workcell's recording to a "
                                                            "running Rerun viewer or server (as hair run --connect)")
    live.add_argument("--spawn", action="store_true", help="with --cell: also stream it to a spawned Rerun viewer")
    live.add_argument("--no-warm", action="store_true", help="do not warm a session just before its next frame is "
                      "due (by default the last frame is run through a shadow session 4 ms before: a frame met "
                      "cold after the idle gap takes some 3x as long; docs/live.md)")
    live.add_argument("--preset", default="hair", help="estimator preset (a name or a preset file)")
    live.add_argument("--param", action="append", metavar="K=V", help="an estimator parameter (repeatable)")
    live.add_argument("--adapt", action="store_true",
                      help="each session's estimator calibrates itself while it runs: re-tuned in a worker thread on "
                           "the reaches it saw end at a goal, changed between reaches (docs/calibration.md)")
    live.set_defaults(func=cmd_live, outputs=[("record", "dir", "--record")])
    _add_commands(live)


def _add_commands(live) -> None:
    """``hair live client``, ``bridge`` and ``send``."""
    commands = live.add_subparsers(dest="live_command")
    client = commands.add_parser("client", help="serve the WebXR headset client (a page a browser headset opens "
                                                "that streams its pose and hands to hair live and shows the answer)")
    client.add_argument("--listen", default="127.0.0.1:8000", metavar="HOST:PORT",
                        help="serve the page here (default 127.0.0.1:8000; 0.0.0.0:8000 for a headset on the network)")
    client.add_argument("--server", default="ws://127.0.0.1:8765", metavar="URL",
                        help="the hair live WebSocket the page connects to (default ws://127.0.0.1:8765)")
    client.set_defaults(func=cmd_live, outputs=[])
    bridge = commands.add_parser("bridge", help="replay a run's arm states as a robot bridge would (the real arm's "
                                                "measured joint state on /arm), to a running hair live --safety")
    bridge.add_argument("run", help="a run folder (its arm.csv) or an arm.csv")
    bridge.add_argument("--rate", type=float, help="states a second (default: the file's own times)")
    bridge.add_argument("--websocket", default="127.0.0.1:8765", metavar="HOST:PORT",
                        help="the hair live server (default 127.0.0.1:8765)")
    bridge.set_defaults(func=cmd_live, outputs=[])
    send = commands.add_parser(
        "send", help="replay a trace as a headset would, to a running hair live (no headset needed)")
    send.add_argument("trace", help="a trace CSV or a run folder (its trace.csv)")
    send.add_argument("--rate", type=float, help="frames a second (default: the trace's own times)")
    send.add_argument("--arm", action="store_true", help="also send the run's arm.csv (the arm's measured joint "
                                                         "states) in each frame, as a real arm's robot bridge would")
    to = send.add_mutually_exclusive_group()
    to.add_argument("--websocket", default="127.0.0.1:8765", metavar="HOST:PORT",
                    help="the hair live server (default 127.0.0.1:8765)")
    to.add_argument("--lsl", metavar="NAME", help="send on the LSL stream NAME instead (hair live --lsl NAME)")
    send.set_defaults(func=cmd_live, outputs=[])
