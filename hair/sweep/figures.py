"""Figures of a one-parameter study made from its sweep: the paper's panels (the probabilities over a
run for several values of the parameter) and the parameter against the measures the paper's text
discusses (time in the unknown state, leading-goal switches, lock fraction), mean and spread over seeds,
one line per preset."""

from __future__ import annotations

import csv
import statistics
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from hair.errors import InvalidInputError
from hair.formats.outputs import atomic_open

__all__ = ["MEASURES", "plot_panels", "plot_study", "study_table"]

MEASURES = (("time_in_state_s.unknown", "time in unknown [s]"), ("leading_goal_switches", "leading-goal switches"),
            ("metrics.median_lock_fraction", "lock fraction (reach before the lock, median)"))


def _values(rows: Sequence[dict[str, Any]], param: str) -> list[Any]:
    values = sorted({r[param] for r in rows if param in r and r.get("status") == "ok"})
    if not values:
        raise InvalidInputError(f"no finished runs vary {param!r}: the sweep's grid must have it")
    return values


def study_table(rows: Sequence[dict[str, Any]], param: str) -> list[dict[str, Any]]:
    """Per (preset, value of ``param``): runs, and mean and standard deviation of each of :data:`MEASURES`."""
    out = []
    ok = [r for r in rows if r.get("status") == "ok"]
    for preset in sorted({r.get("preset", "hair") for r in ok}):
        for value in _values(ok, param):
            mine = [r for r in ok if r.get("preset", "hair") == preset and r.get(param) == value]
            row: dict[str, Any] = {"preset": preset, param: value, "runs": len(mine)}
            for key, _label in MEASURES:
                xs = [float(r[key]) for r in mine if r.get(key) is not None]
                row[f"{key}_mean"] = round(statistics.fmean(xs), 4) if xs else None
                row[f"{key}_sd"] = round(statistics.stdev(xs), 4) if len(xs) > 1 else 0.0
            out.append(row)
    return out


def _save(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt

    with atomic_open(path, "wb") as fh:
        fig.savefig(fh, format=path.suffix.lstrip(".") or "png")
    plt.close(fig)
    return path


def plot_study(rows: Sequence[dict[str, Any]], param: str, path: str | Path, title: str = "") -> Path:
    """``param`` against each of :data:`MEASURES`: mean over seeds with a band of one standard deviation."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    table = study_table(rows, param)
    fig, axes = plt.subplots(1, len(MEASURES), figsize=(4.2 * len(MEASURES), 3.4), dpi=120)
    for preset in sorted({r["preset"] for r in table}):
        mine = [r for r in table if r["preset"] == preset]
        xs = [r[param] for r in mine]
        for ax, (key, label) in zip(axes, MEASURES):
            mean = [r[f"{key}_mean"] for r in mine]
            sd = [r[f"{key}_sd"] for r in mine]
            if any(m is None for m in mean):
                continue
            ax.plot(xs, mean, marker="o", label=preset)
            ax.fill_between(xs, [m - s for m, s in zip(mean, sd)], [m + s for m, s in zip(mean, sd)], alpha=0.2)
            ax.set_xlabel(param)
            ax.set_ylabel(label)
    axes[0].legend(title="preset")
    runs = max(r["runs"] for r in table)
    fig.suptitle(title or f"{param}: mean and one standard deviation over {runs} seeds")
    fig.tight_layout()
    return _save(fig, Path(path))


def _probabilities(folder: Path) -> tuple[list[float], dict[str, list[float]]]:
    with open(folder / "estimates.csv", newline="") as fh:
        reader = csv.DictReader(fh)
        labels = [c[2:] for c in reader.fieldnames or () if c.startswith("p_")]
        t, p = [], {lab: [] for lab in labels}
        for row in reader:
            t.append(float(row["t"]))
            for lab in labels:
                p[lab].append(float(row[f"p_{lab}"]))
    return t, p


def plot_panels(rows: Sequence[dict[str, Any]], param: str, out: str | Path, path: str | Path, preset: str = "paper",
                seed: int = 0, title: str = "") -> Path:
    """The paper's panels: the probabilities over the run for each value of ``param`` (``preset``,
    ``seed``), one panel per value, from the runs' ``estimates.csv`` under the sweep folder ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    mine = sorted((r for r in rows if r.get("status") == "ok" and r.get("preset", "hair") == preset
                   and r.get("seed") == seed and param in r), key=lambda r: r[param])
    if not mine:
        raise InvalidInputError(f"no finished {preset} runs with seed {seed} vary {param!r}")
    colours = {"unknown": "0.55", "irrational": "#9467bd"}
    fig, axes = plt.subplots(len(mine), 1, figsize=(8.0, 1.7 * len(mine) + 0.6), dpi=120, sharex=True)
    axes = [axes] if len(mine) == 1 else list(axes)
    for ax, row in zip(axes, mine):
        t, p = _probabilities(Path(out) / row["run"])
        for k, (label, values) in enumerate(p.items()):
            ax.plot(t, values, lw=1.3, color=colours.get(label, f"C{k}"), label=label)
        ax.set_ylim(-0.03, 1.03)
        ax.set_ylabel(f"{param} = {row[param]:g}" if isinstance(row[param], float) else f"{param} = {row[param]}")
    axes[0].legend(ncol=5, fontsize=7, loc="upper right")
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(title or f"{mine[0]['scenario']}, preset {preset}, seed {seed}: the probabilities for each {param}")
    fig.tight_layout()
    return _save(fig, Path(path))
