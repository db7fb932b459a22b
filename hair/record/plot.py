"""Figures read back out of recordings: the paper's probability plot, one panel per recording.

The probabilities come from the ``.rrd`` itself (``estimate/probability/<state>`` and their series
colours), read with rerun-sdk's ``RrdReader`` chunk by chunk (pyarrow record batches; no query engine
needed). :func:`read_series` is the reader the tests use to check a recording against its summary.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path
from typing import NamedTuple

import numpy as np

from hair.errors import HairError, InvalidInputError
from hair.formats.outputs import atomic_open
from hair.record import entities as E
from hair.types import HANDS

__all__ = ["RecordingReadError", "Series", "TruncatedRecordingWarning", "plot_recordings", "read_probabilities", "read_series"]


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
    from rerun.chunk import RrdReader

    if not path.is_file():
        raise RecordingReadError(f"no recording at {path}")
    try:
        return _read_chunks(RrdReader, path)
    except Exception as exc:  # the reader raises its own error types for broken files
        cut = _TRUNCATED.search(str(exc))
        if cut is None:
            raise RecordingReadError(f"cannot read recording {path}: {exc}") from exc
    # A recording cut short (a killed run, a full disk, a copy in progress): read the messages before the
    # incomplete one. The reader names where that one starts; its frame header is the 16 bytes before.
    import tempfile

    keep = max(int(cut.group(1)) - _FRAME_HEADER, 0)
    with tempfile.TemporaryDirectory() as tmp:
        head = Path(tmp) / path.name
        with open(path, "rb") as src:
            head.write_bytes(src.read(keep))
        try:
            chunks = _read_chunks(RrdReader, head)
        except Exception as exc:
            raise RecordingReadError(f"cannot read recording {path} (truncated at byte {path.stat().st_size}): {exc}") from exc
    if (str(path), path.stat().st_size) not in _WARNED:  # once per file, not once per series read from it
        _WARNED.add((str(path), path.stat().st_size))
        warnings.warn(f"recording {path} is truncated: read its first {keep} of {path.stat().st_size} bytes "
                      f"({len(chunks)} chunks); the rest is lost", TruncatedRecordingWarning, stacklevel=3)
    return chunks


_TRUNCATED = re.compile(r"Message payload \(start (\d+), length \d+\) exceeds file size")
_FRAME_HEADER = 16
_WARNED: set[tuple[str, int]] = set()


class TruncatedRecordingWarning(UserWarning):
    """A recording was read only as far as it goes."""


def _read_chunks(reader_type, path: Path) -> list:
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="RRD file has no footer")
        reader = reader_type(str(path))
    try:
        store = reader.store()
    except Exception as exc:
        if "without footer" not in str(exc):
            raise
        store = reader.stream().collect()
    return list(store.stream())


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
    for name, chunks in times.items():
        t, v = np.concatenate(chunks), np.concatenate(values[name])
        order = np.argsort(t, kind="stable")
        out[name] = Series(t[order], v[order], colours.get(name))
    return out


def read_texts(path: str | Path, entity: str) -> list[tuple[float, str]]:
    """The text documents or log lines logged at ``entity`` (e.g. ``estimate/action``, ``robot/events``)
    as (sim time, text), in time order; empty when the recording has none."""
    entity = "/" + entity.strip("/")
    rows: list[tuple[float, str]] = []
    for chunk in _chunks(Path(path)):
        if chunk.entity_path != entity or chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        column = next((c for c in ("TextDocument:text", "TextLog:text") if c in batch.schema.names), None)
        if column is None or "sim_time" not in batch.schema.names:
            continue
        t = batch.column("sim_time").cast("int64").to_numpy(zero_copy_only=False) * 1e-9
        texts = batch.column(column).to_pylist()
        rows += [(float(a), b[0] if isinstance(b, list) else b) for a, b in zip(t, texts) if b]
    return sorted(rows, key=lambda r: r[0])


ACTION_COLOURS = {"open": "#d9d9d9", "pre_grasp": "#fdd49e", "grasp": "#fc8d59", "point": "#9e9ac8",
                  "stop": "#d7301f", "unknown": "#ffffff"}
"""Colours of the hand actions in the plots' action band."""


def _action_band(ax, hands: list[tuple[str, list[tuple[float, str]]]], t_end: float) -> None:
    """Each hand's actions as coloured spans along a thin axis, one row per hand (top first), labelled
    where there is room."""
    for row, (_, actions) in enumerate(hands):
        y = len(hands) - 1 - row
        for k, (t0, label) in enumerate(actions):
            t1 = actions[k + 1][0] if k + 1 < len(actions) else t_end
            ax.broken_barh([(t0, t1 - t0)], (y, 1), facecolors=ACTION_COLOURS.get(label, "#ffffff"), edgecolor="none")
            if t1 - t0 > 0.08 * t_end:
                ax.text((t0 + t1) / 2, y + 0.5, label, ha="center", va="center", fontsize=6.5)
    ax.set_ylim(0, len(hands))
    ax.set_yticks([len(hands) - 0.5 - row for row in range(len(hands))], [name for name, _ in hands], fontsize=7)
    ax.tick_params(axis="y", length=0)


def read_probabilities(path: str | Path) -> dict[str, Series]:
    """The per-state probability series of a recording."""
    series = read_series(path, E.PROBABILITY)
    if not series:
        raise RecordingReadError(f"{path} holds no estimate/probability series")
    return series


def _title(path: Path) -> str:
    """A panel's default title: the run's scenario, seed and preset from the summary.json beside the
    recording (a run folder), else the folder's name."""
    import json

    try:
        s = json.loads((path.parent / "summary.json").read_text())
        return f"{s['scenario']} (seed {s['seed']}, preset {s['preset']})"
    except (OSError, ValueError, KeyError, TypeError):
        return path.parent.name or path.stem


def plot_recordings(paths: list[str | Path], out: str | Path, titles: list[str] | None = None, columns: int = 3) -> Path:
    """Draw each recording's probabilities (goals in their colours, unknown grey, irrational black) as
    the paper does, one panel per recording, with the hand actions as a band beneath when the recording
    has them, and save to ``out`` (PNG, SVG, PDF by extension)."""
    if titles and len(titles) != len(paths):
        raise InvalidInputError(f"titles: give one per recording ({len(paths)}), got {len(titles)}: {titles}")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not paths:
        raise RecordingReadError("no recordings to plot")
    n = len(paths)
    cols = min(columns, n)
    rows = (n + cols - 1) // cols
    series_of = [read_probabilities(p) for p in paths]
    actions_of = [{side: read_texts(p, E.action(side)) for side in HANDS} for p in paths]
    two = any(a["left"] for a in actions_of)
    band = any(any(a.values()) for a in actions_of)
    fig = plt.figure(figsize=(5.2 * cols, (3.5 if band else 3.2) * rows))
    strip = 1.0 if two else 0.55  # two hands: two rows
    grid = fig.add_gridspec(rows * (2 if band else 1), cols, height_ratios=[6, strip] * rows if band else None)
    axes = []
    for k, path in enumerate(paths):
        r, c = divmod(k, cols)
        ax = fig.add_subplot(grid[r * (2 if band else 1), c], sharey=axes[0] if axes else None)
        axes.append(ax)
        series = series_of[k]
        for name, s in series.items():
            colour = None if s.colour is None else tuple(x / 255 for x in s.colour)
            style = "--" if name in ("unknown", "irrational") else "-"
            ax.plot(s.t, s.values, style, color=colour, label=name, linewidth=1.6)
        ax.set_title(titles[k] if titles else _title(Path(path)))
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
        if c == 0:
            ax.set_ylabel("P(state)")
        ax.legend(fontsize=7, loc="upper right")
        t_end = max(float(s.t[-1]) for s in series.values())
        if band:
            strip = fig.add_subplot(grid[r * 2 + 1, c], sharex=ax)
            acts = actions_of[k]
            _action_band(strip, list(acts.items()) if acts["left"] else [("hand", acts["right"])], t_end)
            strip.set_xlabel("time [s]")
            ax.tick_params(labelbottom=False)
        else:
            ax.set_xlabel("time [s]")
    fig.tight_layout()
    return save_figure(fig, out, dpi=120)


def save_figure(fig, path: str | Path, dpi: int = 120) -> Path:
    """Save a matplotlib figure (format by extension), making the folder, and close it."""
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_open(path, "wb") as fh:  # an interrupted save leaves the old figure, not half of one
        fig.savefig(fh, dpi=dpi, format=path.suffix.lstrip(".").lower() or "png")
    plt.close(fig)
    return path
