"""Reading and writing HMD traces, goal files and estimate timelines.

Trace CSV (one row per HMD sample, ``#`` lines are comments)::

    t,head_x,head_y,head_z,gaze_x,gaze_y,gaze_z,hand_x,hand_y,hand_z
    0.0000,0.0,0.0,1.5,0.50,0.86,-0.71,0.15,-0.20,0.95
    0.0167,0.0,0.0,1.5,0.50,0.86,-0.71,,,

``t`` in seconds, positions in metres in the world frame (z up), gaze = the HMD's forward axis (any
non-zero length, normalised on reading). Empty hand cells mean hand tracking was lost; empty head and
gaze cells mean no HMD pose. A group of three is either all empty or all numbers.

Goals file, JSON (``{"goals": [{"id": "cube", "position": [x, y, z]}, ...]}``) or TOML
(``[[goals]]`` tables with ``id`` and ``position``), chosen by the file extension.
"""

from __future__ import annotations

import csv
import json
import math
import tomllib
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path

from hair.errors import HairError, TraceFormatError
from hair.types import Estimate, Goal, Observation

__all__ = ["TRACE_COLUMNS", "estimate_header", "estimate_row", "iter_trace", "read_trace", "write_trace", "read_goals",
           "write_goals", "write_estimates"]

TRACE_COLUMNS = (
    "t", "head_x", "head_y", "head_z", "gaze_x", "gaze_y", "gaze_z", "hand_x", "hand_y", "hand_z",
)
_GROUPS = {"head": TRACE_COLUMNS[1:4], "gaze": TRACE_COLUMNS[4:7], "hand": TRACE_COLUMNS[7:10]}


def _group(row: dict[str, str], name: str, where: str) -> list[float] | None:
    cells = [row[c].strip() for c in _GROUPS[name]]
    if all(c == "" for c in cells):
        return None
    if any(c == "" for c in cells):
        raise TraceFormatError(f"{where}: {name} cells must be all empty or all numbers, got {cells}")
    try:
        values = [float(c) for c in cells]
    except ValueError as exc:
        raise TraceFormatError(f"{where}: {name} cells must be numbers, got {cells}") from exc
    if not all(math.isfinite(x) for x in values):
        raise TraceFormatError(f"{where}: {name} must be finite, got {cells}")
    return values


def read_trace(path: str | Path) -> list[Observation]:
    """Read a trace CSV into Observations; errors name the file and line."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise TraceFormatError(f"cannot read trace {path}: {exc.strerror}") from exc
    return list(iter_trace(text.splitlines(), str(path)))


def iter_trace(lines: Iterable[str], source: str = "<stream>") -> Iterator[Observation]:
    """Observations from the lines of a trace CSV as they arrive (a file, or a live stream on stdin);
    errors name ``source`` and the line. Raises on a stream that ends before its header."""
    columns: list[str] | None = None
    last_t = -math.inf
    for number, line in enumerate(lines, 1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        where = f"{source}:{number}"
        if columns is None:
            columns = [c.strip() for c in line.split(",")]
            missing = [c for c in TRACE_COLUMNS if c not in columns]
            if missing:
                raise TraceFormatError(f"{where}: header lacks columns {missing}; expected {','.join(TRACE_COLUMNS)}")
            continue
        cells = next(csv.reader([line.rstrip("\r\n")]))
        if len(cells) != len(columns):
            raise TraceFormatError(f"{where}: expected {len(columns)} cells, got {len(cells)}: {line.rstrip()!r}")
        row = dict(zip(columns, cells))
        try:
            t = float(row["t"])
        except ValueError as exc:
            raise TraceFormatError(f"{where}: t must be a number, got {row['t']!r}") from exc
        if not math.isfinite(t) or t < last_t:
            raise TraceFormatError(f"{where}: t must be finite and non-decreasing, got {t} after {last_t}")
        last_t = t
        head, gaze = _group(row, "head", where), _group(row, "gaze", where)
        try:
            yield Observation(t, _group(row, "hand", where), head, gaze)
        except HairError as exc:
            raise TraceFormatError(f"{where}: {exc}") from exc
    if columns is None:
        raise TraceFormatError(f"{source}: no header; expected columns {','.join(TRACE_COLUMNS)}")


def _fmt(values: Sequence[float] | None) -> list[str]:
    return ["", "", ""] if values is None else [f"{x:.6f}" for x in values]


def write_trace(path: str | Path, observations: Sequence[Observation]) -> None:
    """Write Observations as a trace CSV (the format :func:`read_trace` reads)."""
    with open(path, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(TRACE_COLUMNS)
        for o in observations:
            writer.writerow([f"{o.t:.6f}", *_fmt(o.head), *_fmt(o.gaze), *_fmt(o.hand)])


def read_goals(path: str | Path) -> list[Goal]:
    """Read a goals file (.json or .toml)."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise TraceFormatError(f"cannot read goals file {path}: {exc.strerror}") from exc
    try:
        if path.suffix == ".json":
            data = json.loads(raw)
        elif path.suffix == ".toml":
            data = tomllib.loads(raw.decode())
        else:
            raise TraceFormatError(f"goals file {path} must end in .json or .toml")
    except (json.JSONDecodeError, tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise TraceFormatError(f"goals file {path} is not valid {path.suffix[1:]}: {exc}") from exc
    entries = data.get("goals") if isinstance(data, dict) else data
    if not isinstance(entries, list):
        raise TraceFormatError(f"goals file {path} must hold a list 'goals' of {{id, position}} entries")
    goals = []
    for i, entry in enumerate(entries):
        if not isinstance(entry, dict) or "id" not in entry or "position" not in entry:
            raise TraceFormatError(f"goals file {path}: entry {i} must have 'id' and 'position', got {entry!r}")
        try:
            goals.append(Goal(entry["id"], entry["position"]))
        except HairError as exc:
            raise TraceFormatError(f"goals file {path}: entry {i}: {exc}") from exc
    return goals


def write_goals(path: str | Path, goals: Sequence[Goal]) -> None:
    """Write goals as JSON."""
    data = {"goals": [{"id": g.id, "position": [round(x, 6) for x in g.position.tolist()]} for g in goals]}
    Path(path).write_text(json.dumps(data, indent=2) + "\n")


def estimate_header(labels: Sequence[str]) -> list[str]:
    """Columns of the estimate table: t, updated, state, phi, then p_<state> for every state."""
    return ["t", "updated", "state", "phi", *(f"p_{lab}" for lab in labels)]


def estimate_row(e: Estimate) -> list[str]:
    """One row of the estimate table (see :func:`estimate_header`)."""
    return [f"{e.t:.6f}", int(e.updated), e.state, f"{e.phi:.6f}", *(f"{p:.6f}" for p in e.probs)]


def write_estimates(path: str | Path, estimates: Sequence[Estimate]) -> None:
    """Per-sample estimate table: t, updated, state, phi, then p_<state> for every state."""
    if not estimates:
        Path(path).write_text("t,updated,state,phi\n")
        return
    labels = estimates[0].labels
    with open(path, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(estimate_header(labels))
        for e in estimates:
            if e.labels != labels:
                raise HairError(f"estimates at t={e.t} have states {e.labels}, the table has {labels}")
            writer.writerow(estimate_row(e))
