"""One turn of the safety layer beside a supervisor: measure the separation, then stop, resume or re-scale
the arm. The simulated workcell (:class:`hair.coworker.Coworker`) and a real cell's live intent
(:class:`hair.live.intent.RobotIntent`) take the same turn; numpy, Pinocchio and Ruckig only.

The arm's state is the plan's reference (the simulator's arm follows it), or the state a real arm's
controller measured (``measured``): then the motion over the next period is the plan's, from there.
"""

from __future__ import annotations

import numpy as np

from hair.robot.planning import JointState
from hair.robot.safety import SafetyLayer, SafetyTick

__all__ = ["MISSING", "MeasuredArm", "guard_turn", "measured_state", "safety_word", "watch_arm_state"]

MISSING = "no measured arm state in the frame"
"""Why a guarded real arm is stopped while the frames do not say where it is."""


def guard_turn(layer: SafetyLayer, supervisor, t: float, head: np.ndarray, forward: np.ndarray,
               keypoints: dict[str, np.ndarray | None], next_t: float | None = None,
               measured: JointState | None = None) -> SafetyTick:
    """The layer's turn at ``t`` after the supervisor's, from what the HMD measured (``keypoints`` by hand,
    None while lost) against the plan up to ``next_t`` (default one HMD period on); ``measured``: the real
    arm's joint state (default: the plan's). The layer has the last word: nothing the supervisor plans
    escapes it."""
    schedule = supervisor.schedule
    body, speed = layer.body(t, head, forward, keypoints)
    nxt = schedule.state(t + layer.period if next_t is None else next_t).q
    if measured is None:
        state, next_q = schedule.state(t), nxt
    else:
        state, next_q = measured, measured.q + (nxt - schedule.state(t).q)
    tick = layer.update(t, state, next_q, body, speed)
    if tick.action == "stop":
        supervisor.stop(t, tick.reason, by="safety", limits=layer.stop_limits)
    elif tick.action == "resume":
        supervisor.set_speed(t, tick.scale)
        supervisor.resume(t, by="safety")
    elif tick.action == "scale":
        supervisor.set_speed(t, tick.scale)
    return tick


def measured_state(q, dq, t: float, last: tuple[float, np.ndarray] | None, field: str = "arm",
                   max_acceleration: np.ndarray | float = np.inf) -> JointState:
    """A real arm's measured joint state (``q`` [rad], ``dq`` [rad/s], 6 finite values each) at ``t``; the
    acceleration from the last measured velocity (``last``: its time and dq) when it is at most 0.1 s old
    (else 0), within ``max_acceleration`` (the hardest the arm brakes, its protective stop's limit: a
    difference of two noisy speeds may say more than the arm can do). A bad value is an :class:`~hair.errors.InvalidInputError` naming ``field``."""
    from hair.errors import InvalidInputError

    q, dq = np.asarray(q, float), np.asarray(dq, float)
    for name, v in (("q", q), ("dq", dq)):
        if v.shape != (6,) or not np.all(np.isfinite(v)):
            raise InvalidInputError(f"{field}/{name}: the arm's measured joint {'angles' if name == 'q' else 'speeds'} "
                                    f"must be 6 finite numbers, got {v.tolist()}")
    ddq = np.zeros(6)
    if last is not None and 0.0 < t - last[0] <= 0.1:
        ddq = np.clip((dq - last[1]) / (t - last[0]), -max_acceleration, max_acceleration)
    return JointState(q, dq, ddq)


def watch_arm_state(supervisor, layer: SafetyLayer, t: float, seen: bool) -> None:
    """A real arm's state ``seen`` in this frame or not: while it is not, a protective stop holds (owner
    ``arm_state``: an arm the layer cannot see is not guarded); once it is, that stop is lifted."""
    if seen:
        supervisor.resume(t, by="arm_state")
    else:
        supervisor.stop(t, "protective stop: " + MISSING, by="arm_state", limits=layer.stop_limits)


class MeasuredArm:
    """A real arm as the frames report it (``{"q", "dq"}`` or None): its last measured state
    (:func:`measured_state`, the acceleration within the layer's stop limit) and the protective stop held
    while a frame lacks it (:func:`watch_arm_state`)."""

    def __init__(self, layer: SafetyLayer) -> None:
        self.layer = layer
        self.state: JointState | None = None
        self._last: tuple[float, np.ndarray] | None = None

    def read(self, supervisor, t: float, arm) -> JointState | None:
        """This frame's measured state (None without one, the stop then held)."""
        watch_arm_state(supervisor, self.layer, t, arm is not None)
        if arm is None:
            return None
        self.state = measured_state(arm["q"], arm["dq"], t, self._last,
                                    max_acceleration=self.layer.stop_limits.acceleration)
        self._last = (t, self.state.dq)
        return self.state


def safety_word(layer: SafetyLayer, tick: SafetyTick | None, stopped: bool, arm_state: str | None = None) -> dict:
    """The layer's word at one frame for a live answer (output_frame.schema.json's ``safety``); ``tick``
    None: no turn taken (no arm state came), so no separation; ``arm_state`` (measured, missing) where a
    real arm is guarded."""
    word = {"mode": str(layer.config.mode), "action": "stop" if tick is None else tick.action,
            "reason": MISSING if tick is None else tick.reason,
            "speed_scale": round(float(layer.scale if tick is None else tick.scale), 4), "stopped": bool(stopped),
            "separation_m": None if tick is None else round(tick.separation.least_d, 4),
            "margin_m": None if tick is None else round(tick.separation.margin, 4)}
    return word if arm_state is None else {**word, "arm_state": arm_state}
