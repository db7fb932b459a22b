"""``hair live`` on loopback: a soak at 90 Hz with two hands, per transport. The server runs as its own
process (``hair live --goals ... --frame cell``); ``hair.live.send`` replays the two_hands scenario's
trace (both hands' 21 joints, the head) over and over at 90 frames a second, and times each frame from
sending to its answer (round trip, the sender's encoding included); the server reports its own time
from receiving a frame to sending its answer, and its memory (RSS) is read at the start and the end.

    python tools/bench_live.py [--minutes 10] [--transports websocket,lsl]   # writes docs/live_speed.json
    python tools/bench_live.py --cell --minutes 2                           # writes docs/live_cell_speed.json
    python tools/bench_live.py --in-process 3                               # LiveSession.handle alone, best of 3
    python tools/bench_live.py --in-process 3 --gap-ms 11                   # ... asleep between frames, as at 90 Hz
    python tools/bench_live.py --in-process 3 --gap-ms 11 --warm off        # ... and not warmed before each
    python tools/bench_live.py --minutes 2 --warm both                      # -> docs/live_speed_warm_both.json

``--in-process`` times the session's own work per frame (``LiveSession.handle``, the answer's JSON
included) over the two_hands trace at 60 Hz, no transport, best of N rounds, and writes nothing: to compare
code in the same minute, run each checkout's own copy of this tool (it puts its checkout first on the
import path, so ``PYTHONPATH`` does not bring another one in).

With ``--cell`` the server runs the workcell of the scenario's layout as the twin of the cell (``hair
live --cell LAYOUT --robot yield --hands both``, the safety layer in ``scale``): the physics stepped to each
frame's time, the arm driven by the supervisor and the layer, and every answer carrying its state.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import platform
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hair.formats.trace import read_trace, write_goals
from hair.live.send import send_lsl, send_websocket
from hair.runner import run_scenario
from hair.scenario import load_scenario

RATE = 90.0


def rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def frames_for(minutes: float, folder: Path, native: bool = False) -> list:
    """The two_hands run's trace repeated to ``minutes`` at 90 Hz, its clock running on; ``native``: the
    run sampled at 90 Hz (its clock the wall's, as the cell's twin needs), else at the scenario's 60 Hz."""
    scenario = load_scenario("two_hands")
    if native:
        scenario = dataclasses.replace(scenario, sensors=dataclasses.replace(scenario.sensors, rate_hz=RATE))
    run_scenario(scenario, seed=0, out=folder, record=False)
    trace = read_trace(folder / "trace.csv")
    period = trace[-1].t + 1.0 / RATE
    out = []
    while len(out) < minutes * 60 * RATE:
        shift = period * (len(out) // len(trace))
        out += [dataclasses.replace(o, t=o.t + shift) for o in trace]
    return out[: int(minutes * 60 * RATE)]


def soak(transport: str, frames: list, goals: Path, cell: str | None = None, warm: bool = True) -> dict:
    hair = str(Path(sys.executable).parent / "hair")
    where = ["--lsl", "bench-hmd"] if transport == "lsl" else ["--websocket", "127.0.0.1:8798"]
    what = ["--goals", str(goals)] if cell is None else ["--cell", cell, "--robot", "yield", "--rate-hz", str(RATE)]
    server = subprocess.Popen([hair, "live", *what, "--frame", "cell", *where, *([] if warm else ["--no-warm"])],
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        # The server's imports (and the workcell's kernels, warmed before it listens); an LSL server waits
        # 10 s for the stream, and the LSL sender as long for the server's answer outlet: start soon.
        time.sleep(15.0 if cell is not None and transport == "websocket" else 3.0)
        target = "127.0.0.1:8798" if transport == "websocket" else "bench-hmd"
        start_mb = rss_mb(server.pid)
        series, sending = [], threading.Event()

        def poll() -> None:  # the server's memory every 30 s while the frames go (a session's own start included)
            while not sending.wait(30.0):
                series.append(round(rss_mb(server.pid), 1))

        poller = threading.Thread(target=poll, daemon=True)
        poller.start()
        t0 = time.perf_counter()
        answers, latency = (send_websocket(f"ws://{target}", frames, RATE) if transport == "websocket"
                            else send_lsl(target, frames, RATE))
        wall = time.perf_counter() - t0
        sending.set()
        end_mb = rss_mb(server.pid)
        time.sleep(1.0)  # the server closes the session (and reports it) once the sender has gone
    finally:
        server.terminate()
        log = server.communicate(timeout=10)[1]
    ms = np.array(latency) * 1e3
    line = next((x for x in log.splitlines() if x.startswith("hair live:") and "received to answer sent" in x), "")
    return {"transport": transport, "warm": warm, "frames": len(frames), "answered": len(answers),
            "errors": sum(1 for a in answers if "error" in a), "wall_s": round(wall, 1),
            "stream_s": round(frames[-1].t - frames[0].t, 1),
            "arm_moved": cell is not None and len({tuple(a["robot"]["arm"]["q"]) for a in answers if a.get("robot")}) > 1,
            "latency_ms_median": round(float(np.median(ms)), 3), "latency_ms_p99": round(float(np.percentile(ms, 99)), 3),
            "latency_ms_max": round(float(ms.max()), 3), "server_rss_mb_start": round(start_mb, 1),
            "server_rss_mb_end": round(end_mb, 1), "server_rss_mb_every_30_s": series, "server": line.split(", ", 1)[-1]}


def in_process(rounds: int, gap_s: float = 0.0, warm: bool = False) -> str:
    """Median and p99 [ms] of ``LiveSession.handle`` over the two_hands trace's frames, best of ``rounds``;
    with ``gap_s``, the process sleeps that long before each frame, as a server does between frames, and
    with ``warm`` it warms the session WARM_LEAD_S before each frame is due, as a server does."""
    from hair.live import frame_json
    from hair.live.send import frame_of
    from hair.live.server import WARM_LEAD_S
    from hair.live.session import LiveSession
    from hair.sim.layout import load_layout

    scenario = load_scenario("two_hands")
    run = run_scenario(scenario, seed=0, record=False)
    goals = list(load_layout(scenario.layout).goals)
    texts = [json.dumps(frame_of(o)) for o in run.observations]
    best = None
    for _ in range(rounds):
        session, took = LiveSession(goals, frame="cell", hands=("right", "left")), []
        for text in texts:
            if gap_s and warm:
                due = time.perf_counter() + gap_s
                time.sleep(max(gap_s - WARM_LEAD_S, 0.0))
                session.warm()
                time.sleep(max(due - time.perf_counter(), 0.0))
            elif gap_s:
                time.sleep(gap_s)
            t0 = time.perf_counter()
            frame_json.dumps(session.handle(text))
            took.append(time.perf_counter() - t0)
        ms = np.array(took[50:]) * 1e3  # after the first frames (the kernels' first calls)
        now = (float(np.median(ms)), float(np.percentile(ms, 99)))
        best = now if best is None or now[0] < best[0] else best
    gap = f", {gap_s * 1e3:g} ms asleep before each" if gap_s else ""
    gap += f", warmed {WARM_LEAD_S * 1e3:g} ms before each is due" if gap_s and warm else ""
    return (f"{len(texts)} frames, two hands, in one process{gap}: {best[0]:.3f} ms median, {best[1]:.3f} ms p99 "
            f"(best of {rounds})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=10.0)
    parser.add_argument("--transports", default="websocket,lsl")
    parser.add_argument("--cell", action="store_true", help="the server runs the workcell as the cell's twin")
    parser.add_argument("--in-process", type=int, metavar="N", help="time LiveSession.handle alone, best of N")
    parser.add_argument("--gap-ms", type=float, default=0.0,
                        help="with --in-process: sleep this long before each frame (11: a 90 Hz server's wait)")
    parser.add_argument("--warm", choices=("on", "off", "both"), default="on",
                        help="the server warms each session before its next frame is due (hair live's default), "
                        "or not (--no-warm), or both, one after the other per transport (-> docs/live_warm.json)")
    args = parser.parse_args()
    if args.in_process:
        print(in_process(args.in_process, args.gap_ms / 1e3, args.warm == "on"))
        return
    warms = {"on": (True,), "off": (False,), "both": (False, True)}[args.warm]
    with tempfile.TemporaryDirectory() as d:
        frames = frames_for(args.minutes, Path(d) / "run", native=args.cell)
        goals = Path(d) / "goals.json"
        from hair.sim.layout import load_layout

        write_goals(goals, load_layout(load_scenario("two_hands").layout).goals)
        rows = []
        cell = load_scenario("two_hands").layout if args.cell else None
        for transport in args.transports.split(","):
            for warm in warms:
                rows.append(soak(transport, frames, goals, cell, warm))
                print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    out = {"machine": f"{platform.machine()}, Python {platform.python_version()}", "rate_hz": RATE,
           "minutes": args.minutes, "hands": 2, "cell": args.cell, "runs": rows}
    name = "live_cell_speed" if args.cell else "live_speed"
    path = ROOT / "docs" / (f"{name}.json" if args.warm == "on" else f"{name}_warm_{args.warm}.json")
    path.write_text(json.dumps(out, indent=1) + "\n")
    print(json.dumps(out, indent=1))
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
