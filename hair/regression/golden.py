"""Golden runs: a run stored with what it did, and a later run compared with it within tolerances.

A user who writes a scenario (a layout, a worker's path, a retuned preset) says "this run must keep doing
this" with ``hair run SCENARIO --check GOLDEN.json`` (``--update`` writes it): the state segments of at
least ``min_segment_s`` (as the paper reads its figures), the per-sample probabilities, each reach's final
estimate, lock fraction and wrong commit, the robot's events and the safety figures. A difference beyond
its tolerance is one readable line ("cube segment starts 0.18 s later (tol. 0.05 s)"); the golden file
carries the version, the preset and the parameters it was made with, and says so when they differ.
"""

from __future__ import annotations

import json
import os
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hair.errors import InvalidInputError
from hair.estimation.metrics import remove_blips, state_segments
from hair.formats.outputs import atomic_write_text

__all__ = ["Tolerances", "compare", "golden_of", "read_golden", "resolve_source", "source_for", "write_golden"]

FORMAT = 1


@dataclass(frozen=True)
class Tolerances:
    """How far a run may be from its golden one and still pass."""

    shift_s: float = 0.05  # a state segment's start [s]
    prob: float = 0.05  # any per-sample probability
    lock: float = 0.05  # a reach's lock fraction
    event_s: float = 0.1  # a robot event's time [s]
    margin_m: float = 0.005  # the least safety margins [m]
    min_segment_s: float = 0.2  # shorter segments are blips, absorbed by their predecessor


def golden_of(result, tol: Tolerances = Tolerances(), source: str | None = None,
              params: dict | None = None) -> dict[str, Any]:
    """What a run (:class:`hair.runner.RunResult`) did, as a golden record; ``source``: the scenario's
    name or file as it was run, ``params``: the estimator parameters it was given (``--param``), so that
    ``pytest --hair`` (:mod:`hair.regression.pytest_plugin`) runs it again the same way."""
    from hair import __version__

    s = result.summary
    times = [e.t for e in result.estimates]
    segments = remove_blips(state_segments(times, [e.state for e in result.estimates]), tol.min_segment_s)
    out: dict[str, Any] = {
        "format": FORMAT, "hair": __version__, "scenario": s["scenario"], "source": source or s["scenario"],
        "seed": s["seed"], "preset": s["preset"], "params": dict(params or {}),
        "estimator": s["estimator"], "labels": list(result.estimates[0].goal_ids) + ["unknown", "irrational"]
        if result.estimates else [],
        "segments": [[round(a.t_start, 4), a.state] for a in segments],
        "t": [round(t, 6) for t in times],
        "probs": np.round(np.array([e.probs for e in result.estimates]), 5).tolist(),
        "reaches": [{k: r[k] for k in ("goal", "final_estimate", "lock_fraction", "wrong_commit")} for r in s["reaches"]],
    }
    if "robot" in s:
        out["events"] = [[round(e[0], 4), e[1], e[2]] for e in s["robot"]["events"]]
        out["safety"] = {k: s["safety"][k] for k in ("violations", "contacts", "least_true_margin_m", "least_moving_margin_m")}
    return out


def write_golden(path: str | Path, golden: dict[str, Any]) -> Path:
    return atomic_write_text(path, json.dumps(golden, indent=1) + "\n")


def read_golden(path: str | Path) -> dict[str, Any]:
    """A golden file, or an error naming it and what is wrong."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InvalidInputError(f"--check {path}: cannot read it ({exc.strerror or exc}); --update writes it") from None
    except json.JSONDecodeError as exc:
        raise InvalidInputError(f"--check {path}: not a golden run (JSON: {exc})") from None
    missing = sorted({"format", "scenario", "segments", "probs", "reaches"} - set(data))
    if not isinstance(data, dict) or missing:
        raise InvalidInputError(f"--check {path}: not a golden run (missing {missing})")
    return data


def compare(golden: dict[str, Any], now: dict[str, Any], tol: Tolerances = Tolerances()) -> tuple[list[str], list[str]]:
    """(differences beyond tolerance, notes): each a line a person can read. Notes say what differs in
    how the two were made (version, preset, parameters); differences fail the check."""
    notes = _made_with(golden, now)
    diffs = _segments(golden["segments"], now["segments"], tol) + _probabilities(golden, now, tol)
    diffs += _reaches(golden["reaches"], now["reaches"], tol) + _events(golden.get("events"), now.get("events"), tol)
    diffs += _safety(golden.get("safety"), now.get("safety"), tol)
    return diffs, notes


def _made_with(golden: dict, now: dict) -> list[str]:
    notes = []
    for key in ("scenario", "seed", "preset", "hair"):
        if golden.get(key) != now.get(key):
            notes.append(f"{key}: golden {golden.get(key)!r}, this run {now.get(key)!r}")
    old, new = golden.get("estimator", {}), now.get("estimator", {})
    changed = [f"{k} {old.get(k)!r} -> {new.get(k)!r}" for k in sorted(set(old) | set(new)) if old.get(k) != new.get(k)]
    if changed:
        more = f" and {len(changed) - 6} more" if len(changed) > 6 else ""
        notes.append(f"estimator parameters (golden -> this run): {', '.join(changed[:6])}{more}")
    return notes


def _segments(old: list, new: list, tol: Tolerances) -> list[str]:
    a, b = [s for _, s in old], [s for _, s in new]
    if a != b:
        return [(f"state sequence (segments of {tol.min_segment_s:g} s or more) changed: {_first_change(old, new)}; "
                 f"{' > '.join(a)}  ->  {' > '.join(b)}")]
    out = []
    for k, ((t0, state), (t1, _)) in enumerate(zip(old, new)):
        shift = t1 - t0
        if abs(shift) > tol.shift_s + 1e-9:
            out.append(f"{state} segment {k + 1} starts {abs(shift):.2f} s {'later' if shift > 0 else 'earlier'} "
                       f"({t1:.2f} s; tol. {tol.shift_s:g} s)")
    return out


def _first_change(old: list, new: list) -> str:
    """The first segments that differ between two state sequences ([start, state] each), the common head
    and tail set aside: gone, new, or replaced, with their times."""
    a, b = [s for _, s in old], [s for _, s in new]
    head = next((k for k, (x, y) in enumerate(zip(a, b)) if x != y), min(len(a), len(b)))
    tail = 0
    while tail < min(len(a), len(b)) - head and a[-1 - tail] == b[-1 - tail]:
        tail += 1
    gone, came = old[head:len(old) - tail], new[head:len(new) - tail]
    names = lambda segs: " > ".join(s for _, s in segs)
    if not came:
        return f"{names(gone)} segment {head + 1} (at {gone[0][0]:.2f} s) is gone"
    if not gone:
        return f"a new {names(came)} at {came[0][0]:.2f} s (segment {head + 1})"
    return f"segment {head + 1} is {names(came)} at {came[0][0]:.2f} s instead of {names(gone)} at {gone[0][0]:.2f} s"


def _probabilities(golden: dict, now: dict, tol: Tolerances) -> list[str]:
    if golden.get("labels") != now.get("labels"):
        return [f"the states changed: {golden.get('labels')} -> {now.get('labels')}"]
    old, new = np.array(golden["probs"], float), np.array(now["probs"], float)
    if old.shape != new.shape:
        return [f"{len(old)} samples in the golden run, {len(new)} in this one"]
    if not old.size:
        return []
    gap = np.abs(new - old)
    out = []
    for j in np.argsort(-gap.max(axis=0), kind="stable"):  # every probability that moved, the largest first
        k = int(gap[:, j].argmax())
        if gap[k, j] <= tol.prob + 1e-9:
            break
        beyond = int((gap[:, j] > tol.prob).sum())
        out.append(f"P({now['labels'][j]}) differs by up to {gap[k, j]:.2f} (at t = {now['t'][k]:.2f} s: "
                   f"{old[k, j]:.2f} -> {new[k, j]:.2f}; {beyond} of {len(gap)} samples beyond tol. {tol.prob:g})")
    return out


def _reaches(old: list, new: list, tol: Tolerances) -> list[str]:
    if len(old) != len(new):
        return [f"{len(old)} reaches in the golden run, {len(new)} in this one"]
    out = []
    for k, (a, b) in enumerate(zip(old, new), 1):
        where = f"reach {k} ({a['goal']})"
        if a["final_estimate"] != b["final_estimate"]:
            out.append(f"{where}: final estimate {a['final_estimate']} -> {b['final_estimate']}")
        if a["wrong_commit"] != b["wrong_commit"]:
            out.append(f"{where}: wrong commit {'yes' if a['wrong_commit'] else 'no'} -> {'yes' if b['wrong_commit'] else 'no'}")
        if abs(a["lock_fraction"] - b["lock_fraction"]) > tol.lock + 1e-9:
            out.append(f"{where}: lock fraction {a['lock_fraction']:.2f} -> {b['lock_fraction']:.2f} (tol. {tol.lock:g})")
    return out


def _events(old: list | None, new: list | None, tol: Tolerances) -> list[str]:
    if old is None or new is None:
        return [] if old is new else ["the golden run had a robot and this one has none, or the other way round"]
    kinds_old, kinds_new = Counter((e[1], e[2]) for e in old), Counter((e[1], e[2]) for e in new)
    if kinds_old != kinds_new:
        gone = sorted((kinds_old - kinds_new).elements())
        came = sorted((kinds_new - kinds_old).elements())
        return [(f"robot events: {'no longer ' + str(gone) if gone else ''}{'; ' if gone and came else ''}"
                 f"{'new ' + str(came) if came else ''}")]
    out = []
    for a, b in zip(old, new):
        if (a[1], a[2]) == (b[1], b[2]) and abs(b[0] - a[0]) > tol.event_s + 1e-9:
            out.append(f"robot event {a[1]} {a[2]} at {b[0]:.2f} s instead of {a[0]:.2f} s (tol. {tol.event_s:g} s)")
            break
    return out


def _safety(old: dict | None, new: dict | None, tol: Tolerances) -> list[str]:
    if not old or not new:
        return []
    out = [f"safety {k}: {old[k]} -> {new[k]}" for k in ("violations", "contacts") if old[k] != new[k]]
    for k in ("least_true_margin_m", "least_moving_margin_m"):
        if new[k] < old[k] - tol.margin_m:
            out.append(f"safety {k}: {old[k]:+.4f} -> {new[k]:+.4f} m (tol. {tol.margin_m:g} m)")
    return out


def source_for(scenario: str, golden_path: str | Path) -> str:
    """What a golden file at ``golden_path`` stores as its scenario's source: a bundled scenario's name as
    given, a scenario file's path relative to the golden file's own folder (so the golden file runs from
    any working folder, wherever the pair is moved together)."""
    if not scenario.endswith(".py"):
        return scenario
    return os.path.relpath(Path(scenario).resolve(), Path(golden_path).resolve().parent)


def resolve_source(source: str, golden_path: str | Path) -> str:
    """The scenario a golden file names, to load: a name as it is; a file path from the golden file's own
    folder, else (a golden file written relative to the folder it was made in) from each folder above it."""
    if not source.endswith(".py") or Path(source).is_absolute():
        return source
    here = Path(golden_path).resolve().parent
    for folder in (here, *here.parents):
        if (folder / source).exists():
            return str(folder / source)
    return source

