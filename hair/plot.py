"""Figures read back out of recordings: the paper's probability plot, one panel per recording.

The probabilities come from the ``.rrd`` itself (``estimate/probability/<state>`` and their series
colours), read with rerun-sdk's ``RrdReader`` chunk by chunk (pyarrow record batches; no query engine
needed). :func:`read_series` is the reader the tests use to check a recording against its summary.
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np

from hair.errors import HairError

__all__ = ["Series", "read_series", "read_probabilities", "plot_recordings", "RecordingReadError"]


class RecordingReadError(HairError):
    """A recording that cannot be read, or lacks what a figure needs."""


class Series(NamedTuple):
    """One scalar series of a recording: sim times [s] and values, sorted by time; its colour if logged."""

    t: np.ndarray
    values: np.ndarray
    colour: tuple[int, int, int, int] | None


def _chunks(path: Path):
    """Every chunk of a recording. Files written by ``hair run`` carry a footer that indexes them;
    files saved from a live stream (``rerun --save``) do not and are read with one whole-file scan."""
    import warnings

    from rerun.chunk import RrdReader

    if not path.is_file():
        raise RecordingReadError(f"no recording at {path}")
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="RRD file has no footer")
            reader = RrdReader(str(path))
        try:
            store = reader.store()
        except Exception as exc:
            if "without footer" not in str(exc):
                raise
            store = reader.stream().collect()
        return list(store.stream())
    except Exception as exc:  # the reader raises its own error types for broken files
        raise RecordingReadError(f"cannot read recording {path}: {exc}") from exc


def read_series(path: str | Path, prefix: str) -> dict[str, Series]:
    """Scalar series of every entity under ``prefix`` (e.g. ``estimate/probability``), by entity name."""
    path = Path(path)
    prefix = "/" + prefix.strip("/") + "/"
    times: dict[str, list] = {}
    values: dict[str, list] = {}
    colours: dict[str, tuple] = {}
    for chunk in _chunks(path):
        entity = chunk.entity_path
        if not entity.startswith(prefix):
            continue
        name = entity[len(prefix):]
        batch = chunk.to_record_batch()
        cols = batch.schema.names
        if chunk.is_static:
            if "SeriesLines:colors" in cols:
                rgba = int(batch.column("SeriesLines:colors")[0].values[0].as_py())
                colours[name] = ((rgba >> 24) & 255, (rgba >> 16) & 255, (rgba >> 8) & 255, rgba & 255)
            continue
        if "Scalars:scalars" not in cols or "sim_time" not in cols:
            continue
        t = batch.column("sim_time").cast("int64").to_numpy(zero_copy_only=False) * 1e-9
        v = batch.column("Scalars:scalars").flatten().to_numpy(zero_copy_only=False)
        times.setdefault(name, []).append(t)
        values.setdefault(name, []).append(v)
    out = {}
    for name in times:
        t, v = np.concatenate(times[name]), np.concatenate(values[name])
        order = np.argsort(t, kind="stable")
        out[name] = Series(t[order], v[order], colours.get(name))
    return out


def read_probabilities(path: str | Path) -> dict[str, Series]:
    """The per-state probability series of a recording."""
    series = read_series(path, "estimate/probability")
    if not series:
        raise RecordingReadError(f"{path} holds no estimate/probability series")
    return series


def plot_recordings(paths: list[str | Path], out: str | Path, titles: list[str] | None = None, columns: int = 3) -> Path:
    """Draw each recording's probabilities (goals in their colours, unknown grey, irrational black) as
    the paper does, one panel per recording, and save to ``out`` (PNG, SVG, PDF by extension)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not paths:
        raise RecordingReadError("no recordings to plot")
    n = len(paths)
    cols = min(columns, n)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 3.2 * rows), squeeze=False, sharey=True)
    for k, path in enumerate(paths):
        ax = axes[k // cols][k % cols]
        series = read_probabilities(path)
        for name, s in series.items():
            colour = None if s.colour is None else tuple(c / 255 for c in s.colour)
            style = "--" if name in ("unknown", "irrational") else "-"
            ax.plot(s.t, s.values, style, color=colour, label=name, linewidth=1.6)
        ax.set_title(titles[k] if titles else Path(path).parent.name or Path(path).stem)
        ax.set_xlabel("time [s]")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
        if k % cols == 0:
            ax.set_ylabel("P(state)")
        ax.legend(fontsize=7, loc="upper right")
    for k in range(n, rows * cols):
        axes[k // cols][k % cols].axis("off")
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out
