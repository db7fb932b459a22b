"""``hair live``'s transports: WebSocket (JSON text frames) and Lab Streaming Layer (JSON in a string
channel), each carrying :class:`hair.live.session.LiveSession` frames both ways.

WebSocket (``websockets``): the easiest thing for a Unity/MRTK/OpenXR app to send. Each connection is a
session of its own (a fresh estimator); every text frame is answered by one output frame on the same
connection, at once. Lab Streaming Layer (``pylsl``, the optional ``live`` extra): the way research labs
stream HMD pose and eye trackers. ``hair live --lsl NAME`` resolves the stream NAME (type
:data:`LSL_TYPE`, one string channel holding the HMD frame as JSON, time-stamped by LSL's clock, which
replaces the frame's ``t``) and answers on an outlet NAME-estimate (type :data:`LSL_OUT_TYPE`).
"""

from __future__ import annotations

import asyncio
import json
import sys
import threading
import time
from collections import deque
from collections.abc import Callable

from hair.errors import InvalidInputError
from hair.live import frame_json
from hair.live.arm_feed import ARM_PATH
from hair.live.session import LiveSession

__all__ = ["LSL_OUT_TYPE", "LSL_TYPE", "serve_lsl", "serve_websocket"]

WARM_LEAD_S = 0.004
"""How long before the next frame is due a server warms its session (:meth:`LiveSession.warm`, some
0.5-1 ms): early enough that the warming is done when the frame comes, late enough that little else runs
in between."""


class Pace:
    """When a headset's next frame is due, from the spacing of its last frames: a server warms its session
    :data:`WARM_LEAD_S` before (``warm_in``). Frames sent irregularly (a gap among the last ones twice
    their median), faster than every 6 ms (no time to warm; the caches stay warmer too) or slower than
    every 0.25 s are not waited for."""

    def __init__(self, frames: int = 16) -> None:
        self._times: deque[float] = deque(maxlen=frames + 1)

    def arrived(self, t: float) -> None:
        """A frame came at ``t`` (time.perf_counter)."""
        self._times.append(t)

    def warm_in(self, now: float) -> float | None:
        """Seconds from ``now`` until the session should be warmed for the next frame (0: at once); None when
        there is no steady pace to go by."""
        times = self._times
        if len(times) < times.maxlen:
            return None
        gaps = sorted(b - a for a, b in zip(times, list(times)[1:]))
        period = gaps[len(gaps) // 2]
        if not WARM_LEAD_S + 0.002 <= period <= 0.25 or gaps[-1] > 2 * period:
            return None
        return max(times[-1] + period - WARM_LEAD_S - now, 0.0)


LSL_TYPE = "HAIR-HMD"
LSL_OUT_TYPE = "HAIR-estimate"
MAX_MESSAGE_BYTES = 4 << 20
"""The WebSocket server reads messages up to this size [bytes] (a frame past
:data:`hair.live.session.MAX_FRAME_BYTES` is answered with an error); a larger one closes the connection
with code 1009, as the WebSocket protocol has it."""


async def _websocket(make: Callable[[], LiveSession], host: str, port: int, ready: Callable[[int], None] | None,
                     stop: asyncio.Future | None, arm_feed=None, warm: bool = True) -> None:
    from websockets.asyncio.server import serve

    async def handler(connection) -> None:
        if connection.request.path.split("?")[0].rstrip("/") == ARM_PATH:
            await _bridge(connection, arm_feed)
            return
        session, pace, warming = make(), Pace(), None
        loop = asyncio.get_running_loop()
        try:
            async for message in _messages(connection):
                t0 = time.perf_counter()
                if warming is not None:
                    warming.cancel()  # the frame came first
                pace.arrived(t0)
                await connection.send(frame_json.dumps(session.handle(message)))
                done = time.perf_counter()
                session.processing_s.append(done - t0)  # received to answer sent
                delay = pace.warm_in(done) if warm else None
                warming = None if delay is None else loop.call_later(delay, session.warm)
        finally:
            if warming is not None:
                warming.cancel()
            print(f"hair live: a session ended, {session.processing()}", file=sys.stderr, flush=True)
            where = session.close()
            if where:
                print(f"hair live: wrote {where}/trace.csv and goals.json", file=sys.stderr, flush=True)

    loop = asyncio.get_running_loop()
    done = stop if stop is not None else loop.create_future()
    signalled = _stop_on_signals(loop, done)
    async with serve(handler, host, port, max_size=MAX_MESSAGE_BYTES) as server:
        bound = next(iter(server.sockets)).getsockname()[1]
        if ready is not None:
            ready(bound)
        await done
    # Leaving the block closed every connection with 1001 (going away) and let each session write its
    # recording; a signal ends the command as Ctrl-C does (exit 130) once that is done.
    if signalled():
        raise KeyboardInterrupt


def _stop_on_signals(loop: asyncio.AbstractEventLoop, done: asyncio.Future) -> Callable[[], bool]:
    """SIGTERM and SIGINT end the server by ``done`` (its connections closed 1001, not cancelled into
    1011); returns whether one did. Off the main thread (a test's server) signals are left alone."""
    import signal

    got: list[int] = []

    def on(sig: int) -> None:
        got.append(sig)
        if not done.done():
            done.set_result(None)

    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGTERM, signal.SIGINT):
            try:
                loop.add_signal_handler(sig, on, sig)
            except (NotImplementedError, RuntimeError):  # no signal handling in this loop
                pass
    return lambda: bool(got)


async def _messages(connection):
    """A connection's messages until it closes; a client that goes away abruptly (killed, a half-sent
    frame, a message over :data:`MAX_MESSAGE_BYTES`) ends them with one log line, not a traceback."""
    from websockets.exceptions import ConnectionClosedError

    try:
        async for message in connection:
            yield message
    except ConnectionClosedError as exc:
        code = exc.rcvd.code if exc.rcvd is not None else (exc.sent.code if exc.sent is not None else None)
        print(f"hair live: a client went away without closing (code {code})", file=sys.stderr, flush=True)


async def _bridge(connection, arm_feed) -> None:
    """A robot bridge's connection (path ``/arm``): each measured arm state answered by the layer's latest
    word (:class:`hair.live.arm_feed.ArmFeed`), or refused when this server guards no real arm."""
    async for message in connection:
        if arm_feed is None:
            await connection.send(json.dumps({"error": "this server guards no real arm (serve with --robot B --safety "
                                                       "MODE to take the arm's state on /arm)"}))
            continue
        await connection.send(json.dumps(arm_feed.put(message)))


def serve_websocket(make: Callable[[], LiveSession], host: str = "127.0.0.1", port: int = 8765,
                    ready: Callable[[int], None] | None = None, stop: asyncio.Future | None = None,
                    arm_feed=None, warm: bool = True) -> None:
    """Serve sessions over WebSocket at ``host``:``port`` (0: any free port, given to ``ready``) until
    ``stop`` is done or Ctrl-C. ``make`` makes each connection's session; a robot bridge on the path
    ``/arm`` feeds ``arm_feed`` (:class:`hair.live.arm_feed.ArmFeed`), which those sessions read. With
    ``warm``, each session is warmed just before its next frame is due (:class:`Pace`)."""
    try:
        asyncio.run(_websocket(make, host, port, ready, stop, arm_feed, warm))
    except OSError as exc:
        raise InvalidInputError(f"--websocket {host}:{port}: cannot listen there ({exc.strerror or exc})") from None


def serve_lsl(make: Callable[[], LiveSession], name: str, timeout_s: float = 10.0, samples: int | None = None,
              arm_feed=None, warm: bool = True) -> int:
    """Answer the LSL stream ``name`` (type :data:`LSL_TYPE`) on an outlet ``name``-estimate until Ctrl-C
    (or ``samples`` frames); returns the frames answered. With ``arm_feed``, a robot bridge's stream
    ``name``-arm (type ``HAIR-arm``) feeds it, read in a thread of its own. With ``warm``, the session is
    warmed just before its next frame is due (:class:`Pace`)."""
    try:
        import pylsl
    except ImportError:
        raise InvalidInputError("--lsl needs pylsl: pip install -e '.[live]'") from None
    found = pylsl.resolve_byprop("name", name, timeout=timeout_s)
    found = [s for s in found if s.type() == LSL_TYPE]
    if not found:
        raise InvalidInputError(f"--lsl {name}: no LSL stream of that name and type {LSL_TYPE!r} within {timeout_s:g} s")
    inlet = pylsl.StreamInlet(found[0])
    inlet.open_stream(timeout=timeout_s)  # connected before the answer outlet appears: no first frame is lost
    info = pylsl.StreamInfo(f"{name}-estimate", LSL_OUT_TYPE, 1, pylsl.IRREGULAR_RATE, "string", f"{name}-estimate")
    outlet = pylsl.StreamOutlet(info)
    session = make()
    done = 0
    stop = threading.Event()
    if arm_feed is not None:
        threading.Thread(target=_follow_arm, args=(pylsl, f"{name}-arm", arm_feed, stop), daemon=True).start()
    try:
        done = _answer(inlet, outlet, session, samples, warm)
    finally:
        stop.set()
        session.close()
        print(f"hair live: the LSL session ended, {session.processing()}", file=sys.stderr, flush=True)
    return done


def _follow_arm(pylsl, name: str, feed, stop: threading.Event) -> None:
    """Feed ``feed`` from the LSL stream ``name`` (a robot bridge's arm states) until ``stop``; a stream not
    there yet is looked for again every second, a bad sample said once on stderr and skipped."""
    from hair.live.arm_feed import LSL_ARM_TYPE

    inlet, said = None, False
    while not stop.is_set():
        if inlet is None:
            found = [s for s in pylsl.resolve_byprop("name", name, timeout=1.0) if s.type() == LSL_ARM_TYPE]
            if found:
                inlet = pylsl.StreamInlet(found[0])
            continue
        sample, _stamp = inlet.pull_sample(timeout=0.5)
        if sample is None:
            continue
        try:
            feed.put_state(sample[:6], sample[6:12])
        except InvalidInputError as exc:
            if not said:
                print(f"hair live: the arm stream {name}: {exc} (such samples are skipped)", file=sys.stderr, flush=True)
                said = True


SILENT_S = 5.0
"""After this long without a frame [s], ``hair live --lsl`` says the stream has gone quiet (it goes on
waiting: LSL reconnects a stream that comes back; the session and its recording stand)."""


def _answer(inlet, outlet, session: LiveSession, samples: int | None, warm: bool = True) -> int:
    done, last, said, pace, warmed = 0, time.monotonic(), False, Pace(), True
    while samples is None or done < samples:
        delay = None if (warmed or not warm) else pace.warm_in(time.perf_counter())
        sample, stamp = inlet.pull_sample(timeout=1.0 if delay is None else delay)
        if sample is None and delay is not None:  # the next frame is due: warm the session for it
            session.warm()
            warmed = True
            continue
        if sample is None:
            if not said and time.monotonic() - last > SILENT_S:
                print(f"hair live: no frame from the LSL stream for {SILENT_S:g} s (the sender gone?); waiting for "
                      f"it to come back, the session kept ({done} frames so far)", file=sys.stderr, flush=True)
                said = True
            continue
        last, said, warmed = time.monotonic(), False, False
        t0 = time.perf_counter()
        pace.arrived(t0)
        try:
            frame = frame_json.loads(sample[0])
            frame["t"] = stamp  # LSL's clock
        except (json.JSONDecodeError, TypeError):
            frame = sample[0]  # not a JSON object: the session says what is wrong with it
        outlet.push_sample([frame_json.dumps(session.handle(frame))], stamp)
        session.processing_s.append(time.perf_counter() - t0)  # received to answer sent
        done += 1
    return done
