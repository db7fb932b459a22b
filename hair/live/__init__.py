"""The live link: a headset's frames in (WebSocket, LSL, trace rows), each answered at once with the
estimate, the hand actions and, with an arm, its intent and safety word.

The session (:mod:`~hair.live.session`) and the row stream (:mod:`~hair.live.stream`) need numpy alone; the
transports (:mod:`~hair.live.server`, :mod:`~hair.live.send`, :mod:`~hair.live.client` with ``webxr/``) and
the arm sides (:mod:`~hair.live.intent`, :mod:`~hair.live.cell`, :mod:`~hair.live.arm_feed`) are imported
by name, so a trace stream never loads the simulator or the network stack."""

from hair.live.session import GAZES, LiveSession, frame_schema
from hair.live.stream import stream_estimates

__all__ = ["GAZES", "LiveSession", "frame_schema", "stream_estimates"]
