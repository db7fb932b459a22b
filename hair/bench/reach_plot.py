"""One reach of the benchmark, drawn: each estimator's probabilities over the reach, to see why it locks
late or commits wrongly where the table only says that it does.

The reach is picked by its index in the benchmark's per-reach CSV (``quality_<split>_reaches.csv``,
column ``reach``), out of the same reaches ``hair bench quality`` scored (suite split and seeds, or
recorded sessions).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np

from hair.bench.onset import onset_index
from hair.bench.quality import THRESHOLDS, Entry
from hair.bench.reaches import Reach
from hair.errors import InvalidInputError
from hair.estimation.metrics import lock_fraction, wrong_commit
from hair.record.plot import save_figure
from hair.types import IRRATIONAL, UNKNOWN

__all__ = ["Run", "pick", "plot_reach", "run", "scores"]


def pick(reaches: Sequence[Reach], index: int) -> Reach:
    """The reach with this index (as the per-reach CSV numbers them), or a clear error."""
    if isinstance(index, bool) or not isinstance(index, int) or not 0 <= index < len(reaches):
        raise InvalidInputError(f"reach index must be an integer in [0, {len(reaches) - 1}], got {index!r}")
    return reaches[index]


class Run(NamedTuple):
    """One estimator's run over a reach's trace: per-sample probabilities, the states' names, and the
    benchmark's lock fraction and wrong commit ({None: ...} for an HMM preset, one per threshold for a
    peer)."""

    probs: np.ndarray
    names: list[str]
    marks: dict[float | None, tuple[float, bool]]


def run(entry: Entry, reach: Reach) -> Run:
    """``entry`` over the trace of ``reach``, once: what :func:`plot_reach` draws and the figures the
    benchmark scored for that reach."""
    probs, names, timeline = entry.trace(reach.goals, reach.observations)
    a = onset_index(reach)
    marks = {thr: (lock_fraction(states[a:reach.end], reach.truth),
                   wrong_commit(states[a:reach.end], reach.truth)) for thr, states in timeline.items()}
    return Run(probs, names, marks)


def scores(entry: Entry, reach: Reach) -> dict[float | None, tuple[float, bool]]:
    """Lock fraction and wrong commit of ``entry`` on ``reach``: {None: ...} for an HMM preset, one per
    threshold for a peer (the benchmark's figures for that reach)."""
    return run(entry, reach).marks


def plot_reach(reach: Reach, entries: Sequence[Entry], out: str | Path, title: str = "",
               runs: Sequence[Run] | None = None) -> Path:
    """Each estimator's probabilities over the trace of ``reach`` (one panel per estimator): the true
    goal thick and black, the other goals thin, unknown and irrational dashed, the unscored samples
    (before the hand sets off, and after the reach in a session) shaded, a peer's commitment
    thresholds dotted; each panel's title gives its lock fraction and whether it committed wrongly.
    ``runs``: the entries' :func:`run` s, when already made. Saved to ``out`` (PNG, SVG or PDF)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not entries:
        raise InvalidInputError("plot_reach: give at least one estimator")
    if runs is None:
        runs = [run(entry, reach) for entry in entries]
    if len(runs) != len(entries):
        raise InvalidInputError(f"plot_reach: {len(runs)} runs for {len(entries)} estimators")
    obs = reach.observations
    t = [o.t for o in obs]
    t_start = t[onset_index(reach)]
    t_end = t[-1] if reach.end is None else t[reach.end - 1]
    fig, axes = plt.subplots(len(entries), 1, figsize=(8.0, 2.3 * len(entries) + 0.6), sharex=True, squeeze=False)
    cmap = plt.get_cmap("tab10")
    for ax, entry, (probs, names, marks) in zip(axes[:, 0], entries, runs):
        others = 0
        for k, name in enumerate(names):
            if name == reach.truth:
                ax.plot(t, probs[:, k], color="black", linewidth=2.2, label=f"{name} (true)", zorder=3)
            elif name in (UNKNOWN, IRRATIONAL):
                ax.plot(t, probs[:, k], "--", color="0.55" if name == UNKNOWN else "0.15", linewidth=1.3, label=name)
            else:
                ax.plot(t, probs[:, k], color=cmap(others % 10), linewidth=1.0, alpha=0.8, label=name)
                others += 1
        if entry.peer is not None:
            for thr in THRESHOLDS:
                ax.axhline(thr, color="0.7", linestyle=":", linewidth=0.8)
        text = "; ".join(("" if thr is None else f"@{thr:g} ") + f"lock {lock:.2f}" + (", wrong commit" if wrong else "")
                         for thr, (lock, wrong) in marks.items())
        ax.set_title(f"{entry.name}: {text}", fontsize=9, loc="left")
        ax.axvspan(t[0], t_start, color="0.92", zorder=0)
        ax.axvspan(t_end, t[-1], color="0.92", zorder=0)
        ax.set_ylim(-0.02, 1.02)
        ax.set_ylabel("P")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6, loc="center left", bbox_to_anchor=(1.0, 0.5), frameon=False)
    # A session's trace holds every reach: show this one, with a second before it and half after.
    axes[-1, 0].set_xlim(max(t[0], t_start - 1.0), min(t[-1], t_end + 0.5))
    axes[-1, 0].set_xlabel("time [s] (shaded: outside the reach, not scored)")
    fig.suptitle(title or f"truth {reach.truth}: {', '.join(reach.condition.groups().values())}", fontsize=10)
    fig.tight_layout()
    return save_figure(fig, out, dpi=120)
