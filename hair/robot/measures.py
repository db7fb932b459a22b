"""The run's measures of the robot and of its safety, from a :class:`hair.coworker.Coworker`'s records: what
``summary.json`` holds under ``robot`` and ``safety`` (the coworker keeps the records; this reads them)."""

from __future__ import annotations

import statistics
from typing import Any

import numpy as np

from hair.robot.judge import AT_REST_RAD_S

__all__ = ["AT_GOAL_M", "robot_summary", "safety_summary"]

AT_GOAL_M = 0.01
"""The tool counts as at its goal pose within this distance [m]."""


def _first_after(cw, t: float, test) -> float | None:
    for tick in cw.ticks:
        if tick.t >= t and test(tick):
            return tick.t - t
    return None


def _tick_time(cw, t: float) -> float:
    return min((tk.t for tk in cw.ticks), key=lambda x: abs(x - t))


def robot_summary(cw) -> dict[str, Any]:
    """The robot's measures of a run (``summary.json``'s ``robot``): goals chosen and yielded, the events,
    conflicts, the stop, gesture-stop and assist latencies, the arm's tracking of its plan."""
    events = cw.supervisor.events
    ticks = cw.ticks
    qs = np.array([tk.q for tk in ticks])
    speeds = np.r_[0.0, np.abs(np.diff(qs, axis=0)).max(axis=1) / np.diff([tk.t for tk in ticks])]
    at_rest = {tk.t: s < AT_REST_RAD_S for tk, s in zip(ticks, speeds)}
    moving_at = {tk.t: not r for tk, r in zip(ticks, at_rest.values())}
    # Stops from motion only: a yield before the arm set off cancels a pending move and costs nothing.
    stop_latency = [_first_after(cw, e.t, lambda tk: at_rest[tk.t]) for e in events
                    if e.kind == "yielded" and e.detail.startswith("stopping")
                    and moving_at.get(_tick_time(cw, e.t), False)]
    gesture_latency = [_first_after(cw, t, lambda tk: at_rest[tk.t]) for t in cw.gestures.stops]
    assist_latency = []
    if cw.config.behaviour == "assist":
        for e in events:
            if e.kind == "chosen":
                target = cw.hover[e.goal]
                assist_latency.append(_first_after(cw, 
                    e.t, lambda tk, g=e.goal, p=target: tk.goal == g and np.linalg.norm(tk.tool - p) < AT_GOAL_M))
    err = np.array([tk.q - tk.q_ref for tk in ticks])
    tool_err = [np.linalg.norm(cw.kinematics.tool_pose(tk.q_ref).translation - tk.tool) for tk in ticks]
    state_at = {round(tk.t, 6): s for tk, s in zip(ticks, cw._estimates)}
    done = [x for x in stop_latency if x is not None]
    reached = [x for x in assist_latency if x is not None]
    return {
        "behaviour": cw.config.behaviour,
        "preview_s": cw.config.preview_s,
        "goals_chosen": [e.goal for e in events if e.kind == "chosen"],
        "abandoned": [{"t": e.t, "goal": e.goal, "estimate": state_at.get(e.t)} for e in events if e.kind == "yielded"],
        "events": [list(e) for e in events],
        "conflicts": len(cw.conflicts),
        "conflict_list": cw.conflicts,
        "min_hand_robot_distance_m": round(min(tk.hand_distance for tk in ticks), 4) if ticks else None,
        "stop_latency_s": [None if x is None else round(x, 4) for x in stop_latency],
        "stop_latency_median_s": round(statistics.median(done), 4) if done else None,
        "gesture_stops": [round(t, 6) for t in cw.gestures.stops],
        "gesture_stop_latency_s": [None if x is None else round(x, 4) for x in gesture_latency],
        "assist_latency_s": [None if x is None else round(x, 4) for x in assist_latency],
        "assist_latency_median_s": round(statistics.median(reached), 4) if reached else None,
        "tracking_error_max_rad": round(float(np.abs(err).max()), 6) if len(err) else None,
        "tracking_error_rms_rad": round(float(np.sqrt((err ** 2).mean())), 6) if len(err) else None,
        "tool_tracking_error_max_m": round(float(max(tool_err)), 6) if tool_err else None,
    }


def safety_summary(cw) -> dict[str, Any]:
    """The safety measures of the run: the layer's own view (margin, stops, slowing, its cost), the
    judge's from the true poses (violations, least separation), MuJoCo's contacts, the throughput."""
    ticks = cw.safety_ticks
    period = cw.safety.period
    stops = [tk.t for tk in ticks if tk.action == "stop"]
    reached = sum(1 for e in cw.supervisor.events if e.kind == "reached")
    duration = cw.ticks[-1].t - cw.ticks[0].t + period if cw.ticks else 0.0
    cost = np.array(cw.safety_cost_s) * 1e6
    truth = cw.judge.summary()
    return {
        "mode": cw.config.safety.mode,
        "least_margin_m": round(min(tk.separation.margin for tk in ticks), 4) if ticks else None,
        **{k: truth.pop(k) for k in ("least_true_margin_m", "least_moving_margin_m", "least_separation_m")},
        "least_hand_arm_distance_m": round(min(tk.hand_distance for tk in cw.ticks), 4) if cw.ticks else None,
        **truth,
        "protective_stops": len(stops),
        "protective_stop_times_s": [round(t, 6) for t in stops],
        "time_stopped_s": round(period * sum(1 for tk in ticks if tk.stopped), 4),
        "time_slowed_s": round(period * sum(1 for tk in ticks if not tk.stopped and tk.scale < 1.0), 4),
        "goals_reached": reached,
        "throughput_per_min": round(60.0 * reached / duration, 3) if duration > 0 else None,
        "layer_cost_us_mean": round(float(cost.mean()), 1) if cost.size else None,
        "layer_cost_us_p95": round(float(np.percentile(cost, 95)), 1) if cost.size else None,
        **({"note": UNGUARDED_NOTE} if cw.config.safety.mode == "off" else {}),
    }


UNGUARDED_NOTE = ("the safety layer was off, as the paper ran: its violations and contacts are what an unguarded arm "
                  "did (--safety hybrid runs it guarded; docs/safety.md)")
"""What an unguarded run's summary says, once, of why it shows violations and contacts."""
