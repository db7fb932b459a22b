"""What a scenario must do, declared beside it in the domain's words, and checked against a run.

A scenario may carry ``expect=Expect(...)``: the goals the estimate names in order (segments of at least
0.2 s, as the paper reads its figures), states that must or must not appear, how each reach ends, the
robot's events (yielded, reached, stopped ...), the stop gesture's latency, and the safety figures.
``hair run SCENARIO --expect`` checks them and exits 1 with one line per failed expectation;
``pytest --hair scenarios/`` collects every scenario's expectations as tests (:mod:`hair.pytest_plugin`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from hair.estimation.metrics import Segment, remove_blips

__all__ = ["Expect", "check_expectations"]


@dataclass(frozen=True)
class Expect:
    """Expectations of a scenario's run (each None or empty: not checked).

    Attributes:
        goals_named: The goals the estimate names, in order, over segments of ``min_segment_s`` or more
            (unknown and irrational left out).
        states: The whole state sequence over those segments, per preset: ``(("paper", ("unknown",
            "cube", ...)), ...)`` (a preset not listed is not checked).
        includes: States that must be named at some point (e.g. ``irrational`` while facing away).
        excludes: States that must never be named (over segments of ``min_segment_s``).
        final_state: The state at the run's last sample.
        reaches_end_right: Every reach's final estimate is its goal.
        max_wrong_commits: The share of reaches with a wrong commit at most this.
        events: Robot events that must occur, in this order: (kind, goal or None for any).
        min_gesture_stops: The stop gesture stops the arm at least this often.
        max_gesture_stop_latency_s: Each gesture stop has the arm at rest within this [s].
        max_violations, max_contacts: The safety figures at most these.
        seeds: The seeds the expectations hold for (``pytest --hair`` runs each).
        presets: The estimator presets they hold for.
    """

    goals_named: tuple[str, ...] | None = None
    states: tuple[tuple[str, tuple[str, ...]], ...] = ()
    includes: tuple[str, ...] = ()
    excludes: tuple[str, ...] = ()
    final_state: str | None = None
    reaches_end_right: bool = False
    max_wrong_commits: float | None = None
    events: tuple[tuple[str, str | None], ...] = ()
    min_gesture_stops: int | None = None
    max_gesture_stop_latency_s: float | None = None
    max_violations: int | None = None
    max_contacts: int | None = None
    min_segment_s: float = 0.2
    seeds: tuple[int, ...] = (0,)
    presets: tuple[str, ...] = ("hair",)


def check_expectations(expect: Expect, summary: dict[str, Any]) -> list[str]:
    """One line per expectation the run (its ``summary.json``) does not meet; empty if all hold."""
    out: list[str] = []
    segs = remove_blips([Segment(*row) for row in summary["states"]], expect.min_segment_s)
    named = [s.state for s in segs]
    goals = [s for s in named if s not in ("unknown", "irrational")]
    if expect.goals_named is not None and goals != list(expect.goals_named):
        out.append(f"goals named {' > '.join(goals) or 'none'}, expected {' > '.join(expect.goals_named)}")
    wanted = dict(expect.states).get(summary.get("preset"))
    if wanted is not None and named != list(wanted):
        out.append(f"states {' > '.join(named)}, expected {' > '.join(wanted)} ({summary.get('preset')} preset)")
    out += [f"never named {s}" for s in expect.includes if s not in named]
    out += [f"named {s}, expected never" for s in expect.excludes if s in named]
    final = summary["states"][-1][2] if summary["states"] else None
    if expect.final_state is not None and final != expect.final_state:
        out.append(f"ends {final}, expected {expect.final_state}")
    out += _reaches(expect, summary.get("reaches", []), summary.get("metrics", {}))
    out += _robot(expect, summary.get("robot"), summary.get("safety"))
    return out


def _reaches(expect: Expect, reaches: list, metrics: dict) -> list[str]:
    out = []
    if expect.reaches_end_right:
        out += [f"reach {k} ({r['goal']}) ends {r['final_estimate']}" for k, r in enumerate(reaches, 1)
                if r["final_estimate"] != r["goal"]]
    wrong = metrics.get("wrong_commits")
    if expect.max_wrong_commits is not None and wrong is not None and wrong > expect.max_wrong_commits + 1e-9:
        out.append(f"wrong commits {wrong:.2f} of the reaches, expected at most {expect.max_wrong_commits:g}")
    return out


def _robot(expect: Expect, robot: dict | None, safety: dict | None) -> list[str]:
    out = []
    if robot is None:
        wants = expect.events or expect.min_gesture_stops or expect.max_violations is not None
        return ["no robot in this run, expected one"] if wants else []
    k = 0
    events = robot["events"]
    for kind, goal in expect.events:
        while k < len(events) and not (events[k][1] == kind and (goal is None or events[k][2] == goal)):
            k += 1
        if k == len(events):
            out.append(f"robot event {kind} {goal or ''}".rstrip() + " missing (in the expected order)")
            break
        k += 1
    stops = robot.get("gesture_stops", [])
    if expect.min_gesture_stops is not None and len(stops) < expect.min_gesture_stops:
        out.append(f"{len(stops)} stop gesture stop(s), expected at least {expect.min_gesture_stops}")
    latency = [x for x in robot.get("gesture_stop_latency_s", []) if x is not None]
    limit = expect.max_gesture_stop_latency_s
    if limit is not None and (len(latency) < len(stops) or any(x > limit + 1e-9 for x in latency)):
        out.append(f"the arm at rest {latency} s after the gesture stops, expected within {limit:g} s each")
    for key, bound in (("violations", expect.max_violations), ("contacts", expect.max_contacts)):
        if bound is not None and safety is not None and safety[key] > bound:
            out.append(f"{safety[key]} safety {key}, expected at most {bound}")
    return out
