"""What a scenario must do, declared beside it in the domain's words, and checked against a run.

A scenario may carry ``expect=Expect(...)``: the goals the estimate names in order (segments of at least
0.2 s, as the paper reads its figures), states that must or must not appear, how each reach ends, the
robot's events (yielded, reached, stopped ...), the stop gesture's latency, and the safety figures.
``hair run SCENARIO --expect`` checks them and exits 1 with one line per failed expectation;
``pytest --hair scenarios/`` collects every scenario's expectations as tests (:mod:`hair.regression.pytest_plugin`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from hair.errors import InvalidInputError, UnknownNameError
from hair.estimation.metrics import Segment, remove_blips
from hair.robot.modes import EVENT_KINDS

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
        during: Per preset, a state held for at least a share of a span of the run: ``(("paper", 7.0, 9.0,
            "irrational", 0.5), ...)`` (preset, from [s], to [s], state, share in (0, 1]).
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
    during: tuple[tuple[str, float, float, str, float], ...] = ()

    def __post_init__(self) -> None:
        """Refuse a malformed expectation with one line naming the field and the value."""
        _names("goals_named", self.goals_named, optional=True)
        for name in ("includes", "excludes", "presets"):
            _names(name, getattr(self, name))
        _names("final_state", None if self.final_state is None else (self.final_state,), optional=True)
        for entry in self.states:
            if not (isinstance(entry, tuple) and len(entry) == 2 and isinstance(entry[0], str)):
                raise InvalidInputError(f"expect.states: each entry must be (preset, (state, ...)), got {entry!r}")
            _names("states", entry[1])
        for entry in self.events:
            if not (isinstance(entry, tuple) and len(entry) == 2 and entry[0] in EVENT_KINDS
                    and (entry[1] is None or isinstance(entry[1], str))):
                raise InvalidInputError(f"expect.events: each entry must be (kind, goal or None) with kind one of "
                                        f"{list(EVENT_KINDS)}, got {entry!r}")
        for entry in self.during:
            ok = isinstance(entry, tuple) and len(entry) == 5 and isinstance(entry[0], str) and isinstance(entry[3], str)
            if not (ok and _number(entry[1], 0) and _number(entry[2], 0) and entry[1] < entry[2]
                    and _number(entry[4], 0) and 0 < entry[4] <= 1):
                raise InvalidInputError(f"expect.during: each entry must be (preset, from_s, to_s, state, share) with "
                                        f"0 <= from_s < to_s and share in (0, 1], got {entry!r}")
        self._check_numbers()

    def _check_numbers(self) -> None:
        for name, high in (("max_wrong_commits", 1.0), ("max_gesture_stop_latency_s", math.inf)):
            value = getattr(self, name)
            if value is not None and not (_number(value, 0) and value <= high):
                raise InvalidInputError(f"expect.{name} must be a number in [0, {high:g}], got {value!r}")
        for name in ("min_gesture_stops", "max_violations", "max_contacts"):
            value = getattr(self, name)
            if value is not None and not (isinstance(value, int) and not isinstance(value, bool) and value >= 0):
                raise InvalidInputError(f"expect.{name} must be an integer >= 0, got {value!r}")
        if not _number(self.min_segment_s, 0):
            raise InvalidInputError(f"expect.min_segment_s must be a finite number >= 0 [s], got {self.min_segment_s!r}")
        if not self.seeds or not all(isinstance(x, int) and not isinstance(x, bool) and x >= 0 for x in self.seeds):
            raise InvalidInputError(f"expect.seeds must be one or more integers >= 0, got {self.seeds!r}")
        if not isinstance(self.reaches_end_right, bool):
            raise InvalidInputError(f"expect.reaches_end_right must be True or False, got {self.reaches_end_right!r}")

    def check_names(self, goals: Iterable[str]) -> None:
        """Refuse a goal or state the scenario's layout lacks (``goals``: its goal names)."""
        goals = tuple(goals)
        known = {*goals, "unknown", "irrational"}
        named = [("goals_named", g) for g in self.goals_named or ()]
        named += [(f, g) for f in ("includes", "excludes") for g in getattr(self, f)]
        named += [("final_state", self.final_state)] if self.final_state is not None else []
        named += [("states", g) for _, seq in self.states for g in seq]
        named += [("events", g) for _, g in self.events if g is not None]
        named += [("during", e[3]) for e in self.during]
        for field_name, name in named:
            if name not in known:
                raise UnknownNameError(f"expect.{field_name}: unknown goal or state {name!r}; "
                                       f"the layout's goals: {sorted(goals)}")


def _number(value: Any, low: float) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value) and value >= low


def _names(field_name: str, value: Any, optional: bool = False) -> None:
    if value is None and optional:
        return
    if not (isinstance(value, tuple) and all(isinstance(x, str) and x for x in value)):
        raise InvalidInputError(f"expect.{field_name} must be a tuple of names, got {value!r}")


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
    out += _during(expect, summary)
    out += _reaches(expect, summary.get("reaches", []), summary.get("metrics", {}))
    out += _robot(expect, summary.get("robot"), summary.get("safety"))
    return out


def _during(expect: Expect, summary: dict[str, Any]) -> list[str]:
    out = []
    for preset, t0, t1, state, share in expect.during:
        if preset != summary.get("preset"):
            continue
        held = sum(max(0.0, min(b, t1) - max(a, t0)) for a, b, s in summary["states"] if s == state)
        if held < share * (t1 - t0) - 1e-9:
            out.append(f"{state} {held / (t1 - t0):.2f} of {t0:g}-{t1:g} s, expected at least {share:g} "
                       f"({preset} preset)")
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
