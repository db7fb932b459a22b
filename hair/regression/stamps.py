"""Stamps on the docs' figures: which runs each figure is made from, the commit it was made at, and a
digest of those runs' numbers, so a test can tell a figure whose numbers have since changed.

``tools/make_figures.py`` writes ``docs/figures.json`` (:func:`write_stamps`) after making the figures;
``tests/test_figures.py`` re-runs the runs headless and names every figure whose digest moved
(:func:`stale`): the code that makes its numbers changed, and the figure was not remade with it.
"""

from __future__ import annotations

import hashlib
import json
import subprocess
import tempfile
from pathlib import Path
from typing import Any

__all__ = ["FIGURES", "comparable", "run_digest", "stale", "write_stamps"]

FIGURES: dict[str, tuple[tuple[str, str], ...]] = {
    "paper_tests.png": (("paper_test1", "paper"), ("paper_test2", "paper"), ("paper_test3", "paper")),
    "paper_tests_hair.png": (("paper_test1", "hair"), ("paper_test2", "hair"), ("paper_test3", "hair")),
    "hand_actions.png": (("stop_gesture", "hair"), ("flinch", "hair")),
    "two_hands.png": (("two_hands", "hair"), ("left_stop", "hair")),
    "workcell.png": (("yield_random", "hair"),),
    "stop_gesture.png": (("stop_gesture", "hair"),),
    "left_stop.png": (("left_stop", "hair"),),
    "point_goal.png": (("point_goal", "hair"),),
}
"""Each figure of tools/make_figures.py and the (scenario, preset) runs it shows, seed 0."""

_FILES = ("estimates.csv", "trace.csv")
_CLOCK = ("wall_time_s", "real_time_factor", "timing_s", "recording")


def comparable(summary: Any) -> Any:
    """A run's summary without what the wall clock decides (run time, stage times, the safety layer's cost)."""
    if isinstance(summary, dict):
        return {k: comparable(v) for k, v in summary.items() if k not in _CLOCK and "cost" not in k}
    if isinstance(summary, list):
        return [comparable(v) for v in summary]
    return summary


def run_digest(scenario: str, preset: str = "hair", seed: int = 0) -> str:
    """A digest of what a figure shows of one run: its estimates, its trace and its summary's events."""
    from hair.runner import run_scenario
    from hair.scenario import load_scenario

    h = hashlib.sha256()
    with tempfile.TemporaryDirectory() as d:
        result = run_scenario(load_scenario(scenario), seed=seed, preset=preset, out=d, record=False)
        for name in _FILES:
            h.update((Path(d) / name).read_bytes())
    h.update(json.dumps(comparable(result.summary.get("robot")), sort_keys=True, default=str).encode())
    return h.hexdigest()[:16]


def _commit(root: Path) -> str | None:
    try:
        out = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, check=True)
    except (OSError, subprocess.CalledProcessError):
        return None
    return out.stdout.strip()


def write_stamps(path: Path, figures: list[str] | None = None) -> dict[str, Any]:
    """Stamp ``figures`` (default all of :data:`FIGURES`) in ``path``: the commit (HEAD, the figures made
    on top of it) and each run's digest; other figures' stamps stay as they were."""
    stamps = json.loads(path.read_text()) if path.exists() else {}
    commit = _commit(path.resolve().parent)
    for figure in figures or list(FIGURES):
        stamps[figure] = {"made_on_top_of": commit,
                          "runs": {f"{s}@{p}": run_digest(s, p) for s, p in FIGURES[figure]}}
    path.write_text(json.dumps(stamps, indent=1, sort_keys=True) + "\n")
    return stamps


def stale(path: Path) -> list[str]:
    """The figures stamped in ``path`` whose runs no longer give the stamped numbers, each as a line that
    says which run moved; a figure of :data:`FIGURES` with no stamp is stale too."""
    stamps = json.loads(path.read_text()) if path.exists() else {}
    digests: dict[str, str] = {}
    out = []
    for figure, runs in FIGURES.items():
        stamp = stamps.get(figure)
        if stamp is None:
            out.append(f"{figure}: never stamped")
            continue
        for scenario, preset in runs:
            key = f"{scenario}@{preset}"
            if key not in digests:
                digests[key] = run_digest(scenario, preset)
            if stamp["runs"].get(key) != digests[key]:
                out.append(f"{figure}: {key} gives other numbers than when it was made (on top of "
                           f"{str(stamp.get('made_on_top_of'))[:10]})")
    return out
