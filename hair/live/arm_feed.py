"""A real arm's measured joint state on a connection of its own: the robot bridge beside the headset.

A headset app and a robot controller are two programs: the headset streams HMD frames, a robot bridge
(RTDE, ROS, the controller's own interface) the joint state its controller measured. ``hair live --robot
B --safety MODE`` takes the bridge's messages on the WebSocket path ``/arm`` (:data:`ARM_PATH`), each
``{"q": [6 angles, rad], "dq": [6 speeds, rad/s]}`` (or ``{"arm": {...}}``), keeps the latest, and every
headset frame that carries no ``arm`` of its own is guarded from it. A state older than ``max_age_s`` (the
bridge gone, or stalled) is no state: the layer holds a protective stop until a fresh one comes. Each
bridge message is answered by the latest answer's ``robot`` object (the layer's word in ``robot.safety``,
the ghost's plan), with ``age_s`` (how long ago a headset frame made it; null before any), and
``command``: the plan's joint state now (``t`` on the headset's clock, ``q``, ``dq``), the setpoint for
the controller to servo to at its own rate, null while the latest answer is older than
``command_max_age_s`` (the headset silent: nothing guards the plan) or before any. A controller follows
``command``, obeys ``robot.safety`` and holds the arm while ``command`` is null.

Over Lab Streaming Layer (``hair live --lsl NAME``) the bridge publishes a stream ``NAME-arm`` of type
:data:`LSL_ARM_TYPE`, 12 float channels (q1..q6 [rad], dq1..dq6 [rad/s]); the layer's word goes out in
the answers on ``NAME-estimate`` (``robot.safety``), as every answer's does.

The time is the server's own clock (``time.monotonic``) at receipt, since the two senders' clocks differ.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from typing import Any

from hair.errors import InvalidInputError
from hair.robot.guarding import measured_state

__all__ = ["ARM_PATH", "LSL_ARM_TYPE", "ArmFeed"]

ARM_PATH = "/arm"
"""The WebSocket path a robot bridge connects to (``ws://HOST:PORT/arm``)."""
LSL_ARM_TYPE = "HAIR-arm"
"""The LSL stream type of a robot bridge's arm states (12 float channels: q1..q6, dq1..dq6)."""


class ArmFeed:
    """The latest measured arm state from a robot bridge, for the headset sessions of one server."""

    def __init__(self, max_age_s: float = 0.1, clock: Callable[[], float] = time.monotonic,
                 command_max_age_s: float = 0.25) -> None:
        for name, value in (("max_age_s", max_age_s), ("command_max_age_s", command_max_age_s)):
            if not value > 0.0:
                raise InvalidInputError(f"{name} must be > 0, got {value!r}")
        self.max_age_s, self.clock, self.command_max_age_s = max_age_s, clock, command_max_age_s
        self._plan = None  # the arm's schedule and the headset time of the latest answer
        self._t = 0.0
        self._state: dict | None = None
        self._at = -float("inf")
        self._robot: dict | None = None  # the latest answer's robot object, and when it was made
        self._robot_at: float | None = None
        self.received = 0

    def put(self, text: str | bytes) -> dict[str, Any]:
        """One bridge message in (JSON ``{"q", "dq"}`` or ``{"arm": {"q", "dq"}}``); its answer out: the
        latest ``robot`` object and its age, or ``{"error": ...}`` naming the field for a bad message
        (the state kept is then the last good one)."""
        try:
            message = json.loads(text)
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            return {"error": f"not a JSON arm state: {exc}"}
        arm = message.get("arm", message) if isinstance(message, dict) else None
        if not isinstance(arm, dict) or "q" not in arm or "dq" not in arm:
            return {"error": "arm: a message must hold q and dq (6 joint angles [rad] and speeds [rad/s])"}
        try:
            self.put_state(arm["q"], arm["dq"])
        except (InvalidInputError, TypeError, ValueError) as exc:
            return {"error": str(exc)}
        if self._robot_at is None:
            return {"robot": None, "age_s": None, "command": None}
        age = self.clock() - self._robot_at
        command = None
        if self._plan is not None and age <= self.command_max_age_s:
            now = self._t + age  # the headset's clock, carried on by the server's since the latest answer
            state = self._plan.state(now)
            command = {"t": round(now, 4), "q": [round(float(v), 6) for v in state.q],
                       "dq": [round(float(v), 6) for v in state.dq]}
        return {"robot": self._robot, "age_s": round(age, 4), "command": command}

    def put_state(self, q, dq) -> None:
        """One measured state (6 angles [rad], 6 speeds [rad/s]), checked as a frame's arm state is."""
        measured_state(q, dq, 0.0, None)  # raises InvalidInputError naming arm/q or arm/dq
        self._state, self._at = {"q": [float(v) for v in q], "dq": [float(v) for v in dq]}, self.clock()
        self.received += 1

    def latest(self) -> dict | None:
        """The measured state, if it is at most ``max_age_s`` old (else None: no state)."""
        return self._state if self.clock() - self._at <= self.max_age_s else None

    def tell(self, robot: dict | None, t: float = 0.0, plan=None) -> None:
        """The answer a headset frame at ``t`` just got (its ``robot`` object) and the arm's ``plan`` (a
        schedule: ``state(t)``), for the bridge's next reply."""
        self._robot, self._robot_at, self._t, self._plan = robot, self.clock(), t, plan
