"""A diff a person can look at: a golden run's probability timeline overlaid with a later run's, the state
segments of both as bands, and the segments that moved beyond tolerance marked (``hair plot --diff``;
``hair run --check`` writes it beside a failing run)."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

from hair.errors import InvalidInputError
from hair.estimation.metrics import remove_blips, state_segments
from hair.regression.golden import Tolerances, compare, read_golden

__all__ = ["moved_segments", "plot_diff", "timeline_of"]

DEFAULT = Tolerances()
_STYLE = {"unknown": {"color": "grey"}, "irrational": {"color": "black"}}  # goals take the colour cycle


def timeline_of(path: str | Path, tol: Tolerances = DEFAULT) -> dict[str, Any]:
    """A golden file, or a run folder (its ``estimates.csv``, with ``summary.json`` beside it if there),
    as the golden record's timeline fields (``t``, ``labels``, ``probs``, ``segments``, ``reaches``)."""
    path = Path(path)
    if path.is_file():
        return read_golden(path)
    table = path / "estimates.csv"
    try:
        with open(table, newline="", encoding="utf-8") as fh:
            rows = list(csv.DictReader(fh))
    except OSError as exc:
        raise InvalidInputError(f"{path}: neither a golden file nor a run folder with estimates.csv ({exc.strerror})") from None
    if not rows or "t" not in rows[0]:
        raise InvalidInputError(f"{table}: no estimates (a t column and p_* columns)")
    labels = [k[2:] for k in rows[0] if k.startswith("p_")]
    t = [float(r["t"]) for r in rows]
    segments = remove_blips(state_segments(t, [r["state"] for r in rows]), tol.min_segment_s)
    return {"scenario": path.name, "t": t, "labels": labels, "probs": [[float(r[f"p_{k}"]) for k in labels] for r in rows],
            "segments": [[round(s.t_start, 4), s.state] for s in segments], "reaches": []}


def moved_segments(golden: dict, now: dict, tol: Tolerances = DEFAULT) -> list[tuple[float, float, str]]:
    """(golden start, new start, state) of each segment that starts more than ``tol.shift_s`` apart, where
    both runs have the same state sequence."""
    old, new = golden["segments"], now["segments"]
    if [s for _, s in old] != [s for _, s in new]:
        return []
    return [(a, b, state) for (a, state), (b, _) in zip(old, new) if abs(b - a) > tol.shift_s + 1e-9]


def plot_diff(golden: dict, now: dict, out: str | Path, title: str | None = None, tol: Tolerances = DEFAULT) -> Path:
    """Draw ``now`` (solid) over ``golden`` (dashed): per state its probability, the two runs' segments as
    bands below, each moved segment as a span from its golden start to its new one; the first difference
    beyond tolerance as the title. Returns the figure's path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hair.record.plot import save_figure

    if not now.get("reaches"):  # a run folder's timeline has no reaches: compare the timelines alone
        golden = {**golden, "reaches": []}
    diffs = compare(golden, now, tol)[0]
    fig, (ax, bands) = plt.subplots(2, 1, figsize=(10, 4.6), sharex=True, gridspec_kw={"height_ratios": [4, 1]})
    labels = now["labels"]
    colours = {}
    for j, label in enumerate(labels):
        style = _STYLE.get(label, {})
        line, = ax.plot(now["t"], [p[j] for p in now["probs"]], lw=1.6, label=label, **style)
        colours[label] = line.get_color()
        if label in golden["labels"]:
            k = golden["labels"].index(label)
            ax.plot(golden["t"], [p[k] for p in golden["probs"]], lw=1.2, ls="--", color=line.get_color(), alpha=0.7)
    for a, b, state in moved_segments(golden, now, tol):
        ax.axvspan(min(a, b), max(a, b), color="#d62728", alpha=0.18)
        ax.annotate(f"{state} {b - a:+.2f} s", (max(a, b), 1.02), fontsize=7, color="#d62728", annotation_clip=False)
    end = max(now["t"][-1] if now["t"] else 0.0, golden["t"][-1] if golden["t"] else 0.0)
    for row, (name, run) in enumerate((("golden", golden), ("this run", now))):
        segs = run["segments"]
        for k, (start, state) in enumerate(segs):
            stop = segs[k + 1][0] if k + 1 < len(segs) else end
            bands.barh(row, stop - start, left=start, color=colours.get(state, "#999999"), height=0.8)
            bands.text(start + 0.02, row, state, va="center", fontsize=6)
    bands.set_yticks([0, 1], ["golden", "this run"], fontsize=7)
    ax.set_ylabel("P(state)")
    ax.set_ylim(-0.02, 1.05)
    ax.legend(fontsize=7, loc="upper right", title="solid: this run, dashed: golden", title_fontsize=7)
    bands.set_xlabel("time [s]")
    head = title or f"{now.get('scenario', '')} against its golden run"
    ax.set_title(f"{head}\n{diffs[0] if diffs else 'as the golden run, within tolerances'}", fontsize=9)
    fig.tight_layout()
    path = Path(out)
    save_figure(fig, path)
    plt.close(fig)
    return path
