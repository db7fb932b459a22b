"""``hair live send``: a headset for trying ``hair live`` without one. A trace (or a run's ``trace.csv``) is
sent as the frames an app would send, in the cell's frame (``"frame": "cell"``), at its own pace or a
given rate, over WebSocket or Lab Streaming Layer; every answer is collected, and the time from sending
a frame to its answer measured (the loopback latency ``tools/bench_live.py`` reports)."""

from __future__ import annotations

import json
import time
from collections.abc import Sequence
from typing import Any

from scipy.spatial.transform import Rotation

from hair.errors import InvalidInputError
from hair.human.headset import level_frame
from hair.types import Observation

__all__ = ["frame_of", "send_arm_states", "send_lsl", "send_websocket"]


def frame_of(obs: Observation) -> dict[str, Any]:
    """One HMD frame (hair/schemas/hmd_frame.schema.json) of an observation: the head's pose from its
    position and gaze (level left axis), the eye ray where there is one, each hand's 21 joints (a hand
    with only its point sends that point as every joint)."""
    frame: dict[str, Any] = {"t": obs.t, "frame": "cell"}
    if obs.head is not None:
        quat = Rotation.from_matrix(level_frame(obs.gaze)).as_quat()
        frame["head"] = {"position": obs.head.tolist(), "orientation": quat.tolist()}
    else:  # the schema needs a head: an HMD always knows its own pose; a trace without one sends a level one
        frame["head"] = {"position": [0.0, 0.0, 1.6], "orientation": [0.0, 0.0, 0.0, 1.0]}
    if obs.eye_origin is not None:
        frame["eye_gaze"] = {"origin": obs.eye_origin.tolist(), "direction": obs.eye_gaze.tolist()}
    hands = {}
    for side in ("right", "left"):
        joints, point = obs.joints(side), obs.point(side)
        if joints is not None:
            hands[side] = {"joints": joints.tolist()}
        elif point is not None:
            hands[side] = {"joints": [point.tolist()] * 21}
        else:
            hands[side] = None
    frame["hands"] = hands
    return frame


def _pace(times: Sequence[float], rate: float | None) -> list[float]:
    """When each message is due [s from the start]: its own ``times``, or ``rate`` a second."""
    if rate is not None:
        if not rate > 0:
            raise InvalidInputError(f"--rate must be > 0 frames a second, got {rate!r}")
        return [k / rate for k in range(len(times))]
    t0 = times[0] if times else 0.0
    return [t - t0 for t in times]


def _connect(url: str, timeout_s: float):
    from websockets.sync.client import connect

    try:
        return connect(url, open_timeout=timeout_s)
    except (OSError, TimeoutError) as exc:
        raise InvalidInputError(f"--websocket {url}: cannot connect ({exc})") from None


def send_arm_states(url: str, states: Sequence[tuple[float, Any, Any]], rate: float | None = None,
                    timeout_s: float = 5.0) -> list[dict]:
    """A robot bridge for trying ``hair live --robot B --safety MODE`` without a robot: each (t, q, dq) of a
    run's ``arm.csv`` (:func:`hair.formats.arm_states.read_arm_states`) sent to ``url`` + ``/arm`` when due (its
    own times, or ``rate`` a second), as a controller's bridge would; the replies (the layer's latest
    word, :class:`hair.live.arm_feed.ArmFeed`) returned."""
    from hair.live.arm_feed import ARM_PATH

    replies = []
    with _connect(url.rstrip("/") + ARM_PATH, timeout_s) as ws:
        start = time.perf_counter()
        for (_t, q, dq), at in zip(states, _pace([s[0] for s in states], rate)):
            wait = at - (time.perf_counter() - start)
            if wait > 0:
                time.sleep(wait)
            ws.send(json.dumps({"q": [float(v) for v in q], "dq": [float(v) for v in dq]}))
            replies.append(json.loads(ws.recv(timeout=timeout_s)))
    return replies


def send_websocket(url: str, observations: Sequence[Observation], rate: float | None = None,
                   timeout_s: float = 5.0, arms: Sequence[dict] | None = None) -> tuple[list[dict], list[float]]:
    """Send the frames to ``url`` (ws://HOST:PORT) in real time, each answer awaited: (answers, the
    latency of each [s], sending to answer). ``arms``: each frame's measured arm state (``{"q", "dq"}``)."""
    ws = _connect(url, timeout_s)

    def exchange(text: str) -> dict:
        ws.send(text)
        return json.loads(ws.recv(timeout=timeout_s))

    with ws:
        return _replay(observations, rate, exchange, arms)


def send_lsl(name: str, observations: Sequence[Observation], rate: float | None = None,
             timeout_s: float = 10.0, arms: Sequence[dict] | None = None) -> tuple[list[dict], list[float]]:
    """Send the frames on an LSL outlet ``name`` (type HAIR-HMD) once ``hair live --lsl NAME`` listens,
    reading its answers from ``NAME-estimate``: (answers, the latency of each [s]); ``arms`` as
    :func:`send_websocket`'s."""
    try:
        import pylsl
    except ImportError:
        raise InvalidInputError("--lsl needs pylsl: pip install -e '.[live]'") from None
    from hair.live.server import LSL_TYPE

    outlet = pylsl.StreamOutlet(pylsl.StreamInfo(name, LSL_TYPE, 1, pylsl.IRREGULAR_RATE, "string", f"{name}-send"))
    found = pylsl.resolve_byprop("name", f"{name}-estimate", timeout=timeout_s)
    if not found:
        raise InvalidInputError(f"--lsl {name}: no answer outlet {name}-estimate within {timeout_s:g} s "
                                f"(is hair live --lsl {name} running?)")
    inlet = pylsl.StreamInlet(found[0])
    inlet.open_stream(timeout=timeout_s)
    if not outlet.wait_for_consumers(timeout_s):
        raise InvalidInputError(f"--lsl {name}: hair live did not connect to the stream within {timeout_s:g} s")
    def exchange(text: str) -> dict:
        outlet.push_sample([text])
        sample, _ = inlet.pull_sample(timeout=timeout_s)
        if sample is None:
            raise InvalidInputError(f"--lsl {name}: no answer within {timeout_s:g} s")
        return json.loads(sample[0])

    return _replay(observations, rate, exchange, arms)


def arm_frames(observations: Sequence[Observation], states: Sequence[tuple[float, Any, Any]]) -> list[dict]:
    """Each observation's measured arm state (``{"q", "dq"}``) from a run's ``arm.csv`` rows
    (:func:`hair.formats.arm_states.read_arm_states`), matched by time (to 1 us); a sample without one is an error."""
    by_t = {round(t, 6): {"q": list(map(float, q)), "dq": list(map(float, dq))} for t, q, dq in states}
    out = []
    for obs in observations:
        arm = by_t.get(round(obs.t, 6))
        if arm is None:
            raise InvalidInputError(f"arm.csv has no arm state at t = {obs.t:.6f} s, a sample of the trace")
        out.append(arm)
    return out


def _replay(observations: Sequence[Observation], rate: float | None, exchange,
            arms: Sequence[dict] | None = None) -> tuple[list[dict], list[float]]:
    """Each observation's frame (with its arm state from ``arms``) through ``exchange`` (send, await the
    answer) when it is due: (answers, the time of each exchange [s], the frame's encoding included)."""
    due = _pace([o.t for o in observations], rate)
    answers, latency = [], []
    start = time.perf_counter()
    for k, (obs, at) in enumerate(zip(observations, due)):
        wait = at - (time.perf_counter() - start)
        if wait > 0:
            time.sleep(wait)
        sent = time.perf_counter()
        frame = frame_of(obs)
        if arms is not None:
            frame["arm"] = arms[k]
        answers.append(exchange(json.dumps(frame)))
        latency.append(time.perf_counter() - sent)
    return answers, latency
