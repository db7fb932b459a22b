"""The quality benchmark's figures: the three measures per estimator, and the lock-against-wrong-commits
trade-off of the peers' thresholds."""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Any

__all__ = ["plot_summary", "plot_tradeoff"]


def plot_summary(summary: Sequence[dict[str, Any]], path: str | Path, title: str = "") -> Path:
    """A bar chart of the three measures per estimator (overall rows)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [r for r in summary if r["group"] == "all"]
    names = [r["estimator"] for r in rows]
    fig, axes = plt.subplots(1, 3, figsize=(15, 0.32 * len(rows) + 1.6), sharey=True)
    for ax, key, caption in zip(axes, ("final_accuracy", "median_lock_fraction", "wrong_commits"),
                                ("final accuracy (higher is better)", "median lock fraction (lower)", "wrong commits (lower)")):
        values = [r[key] for r in rows]
        colours = ["tab:green" if n.startswith("hair") else "tab:blue" if n.startswith("paper") else "tab:gray" for n in names]
        ax.barh(names, values, color=colours)
        # Wrong commits are a few percent: their own scale, and three decimals.
        top = 1.0 if key != "wrong_commits" else max(0.05, 1.2 * max(values, default=0.0))
        ax.set_xlim(0, top)
        ax.set_title(caption, fontsize=10)
        for y, v in enumerate(values):
            ax.text(min(v + 0.01 * top, 0.88 * top), y, f"{v:.3f}" if key == "wrong_commits" else f"{v:.2f}",
                    va="center", fontsize=7)
    axes[0].invert_yaxis()
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    from hair.record.plot import save_figure

    return save_figure(fig, path, dpi=110)


def plot_tradeoff(summary: Sequence[dict[str, Any]], path: str | Path, title: str = "",
                  target: tuple[float, float] | None = None) -> Path:
    """Wrong commits against median lock fraction (overall rows), each peer's thresholds joined by a
    line, final accuracy written at each point: early and rarely wrong is the lower left corner.
    ``target`` (lock, wrong) shades the corner a target asks for."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [r for r in summary if r["group"] == "all"]
    curves: dict[str, list[dict]] = defaultdict(list)
    for r in rows:
        curves[r["estimator"].split("@")[0]].append(r)
    fig, ax = plt.subplots(figsize=(10, 5.5))
    others = ["tab:blue", "tab:orange", "tab:red", "tab:purple", "tab:brown", "tab:pink", "tab:gray", "tab:olive",
              "tab:cyan"]  # green is hair's
    for k, (name, points) in enumerate(curves.items()):
        hair = name == "hair"
        x = [r["median_lock_fraction"] for r in points]
        y = [r["wrong_commits"] for r in points]
        ax.plot(x, y, "-o" if len(points) > 1 else "o", color="tab:green" if hair else others[k % len(others)],
                markersize=11 if hair else 6, linewidth=1.2, label=name, zorder=3 if hair else 2)
        for r in points:
            thr = r["estimator"].split("@")[1] if "@" in r["estimator"] else ""
            text = f"hair {r['final_accuracy']:.2f}" if hair else f"{r['final_accuracy']:.2f}" + (f" @{thr}" if thr else "")
            ax.annotate(text, (r["median_lock_fraction"], r["wrong_commits"]), textcoords="offset points",
                        xytext=(8, -14) if hair else (5, 4), fontsize=8 if hair else 7,
                        color="tab:green" if hair else "0.3", weight="bold" if hair else "normal")
    if target is not None:
        ax.add_patch(plt.Rectangle((-0.03, -0.01), target[0] + 0.03, target[1] + 0.01, color="tab:green", alpha=0.15,
                                   zorder=1, label=f"target: lock <= {target[0]:g}, wrong <= {target[1]:g}"))
    ax.set_xlabel("median lock fraction (earlier is better)")
    ax.set_ylabel("wrong commits (share of reaches)")
    ax.set_xlim(-0.03, 1.08)
    ax.set_ylim(bottom=-0.01)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_title((title + "\n" if title else "") + "final accuracy at each point; peers at thresholds 0.5, 0.7, 0.9",
                 fontsize=9)
    fig.tight_layout()
    from hair.record.plot import save_figure

    return save_figure(fig, path, dpi=110)
