"""Reading and writing HMD traces, goal files and reaches files (the estimate table: :mod:`hair.formats.estimates`).

Trace CSV (one row per HMD sample, ``#`` lines are comments)::

    t,head_x,head_y,head_z,gaze_x,gaze_y,gaze_z,hand_x,hand_y,hand_z
    0.0000,0.0,0.0,1.5,0.50,0.86,-0.71,0.15,-0.20,0.95
    0.0167,0.0,0.0,1.5,0.50,0.86,-0.71,,,

``t`` in seconds, positions in metres in the world frame (z up), gaze = the HMD's forward axis (any
non-zero length, normalised on reading). Empty hand cells mean hand tracking was lost; empty head and
gaze cells mean no HMD pose. A group of three is either all empty or all numbers.

Optionally the left hand follows, ``left_x, left_y, left_z`` (then ``hand_*`` is the right hand; empty
cells while the left hand is lost), for :class:`~hair.estimation.TwoHandEstimator`, which ``hair
estimate`` uses when the columns are there.

Optionally the 21 hand joints follow, ``kp0_x, kp0_y, kp0_z, ..., kp20_z`` (order: hair.human.hand), for
the hand action; all 63 cells empty or all numbers. Traces written by ``hair run`` carry them. The left
hand's joints are ``lkp0_x ... lkp20_z`` alike (then ``kp*`` are the right hand's).

Optionally an eye tracker's gaze ray follows, ``eye_x, eye_y, eye_z, eye_dx, eye_dy, eye_dz`` (its
origin and direction; all six empty while it reports none), read by ``hair estimate --gaze eyes``.

Goals file, JSON (``{"goals": [{"id": "cube", "position": [x, y, z]}, ...]}``) or TOML
(``[[goals]]`` tables with ``id`` and ``position``), chosen by the file extension.

Reaches file (the ground truth of a trace, for scoring estimators on it; ``#`` lines are comments)::

    t_start,t_end,goal
    0.5,1.7,cylinder
    2.65,3.85,cube

one row per reach: when the hand set off and when it arrived [s, the trace's clock], and its goal.
"""

from __future__ import annotations

import csv
import io
import json
import math
import tomllib
from collections.abc import Callable, Iterable, Iterator, Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np

from hair.errors import HairError, TraceFormatError
from hair.formats.outputs import atomic_open, atomic_write_text
from hair.types import HANDS, Goal, Observation

__all__ = [
    "EYE_COLUMNS",
    "HAND_COLUMNS",
    "JOINT_COLUMNS",
    "KEYPOINT_COLUMNS",
    "LEFT_HAND_COLUMNS",
    "LEFT_KEYPOINT_COLUMNS",
    "REACH_COLUMNS",
    "TRACE_COLUMNS",
    "LabelledReach",
    "iter_trace",
    "read_goals",
    "read_reaches",
    "read_trace",
    "write_goals",
    "write_reaches",
    "write_trace",
]

TRACE_COLUMNS = (
    "t", "head_x", "head_y", "head_z", "gaze_x", "gaze_y", "gaze_z", "hand_x", "hand_y", "hand_z",
)
LEFT_HAND_COLUMNS = ("left_x", "left_y", "left_z")
EYE_COLUMNS = ("eye_x", "eye_y", "eye_z", "eye_dx", "eye_dy", "eye_dz")
KEYPOINT_COLUMNS = tuple(f"kp{i}_{axis}" for i in range(21) for axis in "xyz")
LEFT_KEYPOINT_COLUMNS = tuple(f"l{c}" for c in KEYPOINT_COLUMNS)
HAND_COLUMNS = {"right": TRACE_COLUMNS[7:10], "left": LEFT_HAND_COLUMNS}
"""The point columns of each hand (:data:`~hair.types.HANDS`); a one-hand trace's hand is ``right``."""
JOINT_COLUMNS = {"right": KEYPOINT_COLUMNS, "left": LEFT_KEYPOINT_COLUMNS}
"""The 63 joint columns of each hand."""
_POINT_GROUP, _JOINT_GROUP = {"right": "hand", "left": "left_hand"}, {"right": "keypoints", "left": "left_keypoints"}
_GROUPS = {"head": TRACE_COLUMNS[1:4], "gaze": TRACE_COLUMNS[4:7], "eye": EYE_COLUMNS[:3], "eye_dir": EYE_COLUMNS[3:],
           **{_POINT_GROUP[h]: HAND_COLUMNS[h] for h in HAND_COLUMNS}, **{_JOINT_GROUP[h]: JOINT_COLUMNS[h] for h in JOINT_COLUMNS}}


def _group(row: dict[str, str], name: str, where: str) -> list[float] | None:
    columns = _GROUPS[name]
    cells = [row[c].strip() for c in columns]
    if all(c == "" for c in cells):
        return None

    def shown(bad: list[int]) -> object:  # the cells themselves for a triple, the bad columns for keypoints
        return cells if len(cells) == 3 else {columns[i]: cells[i] for i in bad[:6]}

    empty = [i for i, c in enumerate(cells) if c == ""]
    if empty:
        raise TraceFormatError(f"{where}: {name} cells must be all empty or all numbers, got {shown(empty)}")
    values, bad = [], []
    for i, c in enumerate(cells):
        try:
            values.append(float(c))
        except ValueError:
            bad.append(i)
    if bad:
        raise TraceFormatError(f"{where}: {name} cells must be numbers, got {shown(bad)}")
    nonfinite = [i for i, x in enumerate(values) if not math.isfinite(x)]
    if nonfinite:
        raise TraceFormatError(f"{where}: {name} must be finite, got {shown(nonfinite)}")
    return values


def read_trace(path: str | Path, on_bad_row: Callable[[TraceFormatError], None] | None = None) -> list[Observation]:
    """Read a trace CSV into Observations; errors name the file and line (``on_bad_row``: skip malformed
    rows instead, as :func:`iter_trace`)."""
    path = Path(path)
    observations = list(iter_trace(_read_text(path, "trace").splitlines(), str(path), on_bad_row))
    if not observations:
        raise TraceFormatError(f"trace {path} holds a header but no sample" +
                               (" that could be read" if on_bad_row is not None else ""))
    return observations


def _read(path: Path, what: str) -> bytes:
    """The bytes of a file, or a TraceFormatError naming ``what`` and the path."""
    try:
        return path.read_bytes()
    except OSError as exc:
        raise TraceFormatError(f"cannot read {what} {path}: {exc.strerror}") from exc


def _read_text(path: Path, what: str) -> str:
    """:func:`_read` decoded as UTF-8 (a leading byte-order mark, as spreadsheet exports write, is
    dropped), or a TraceFormatError naming ``what`` and the path."""
    try:
        return _read(path, what).decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise TraceFormatError(f"{what} {path} is not UTF-8 text: {exc}") from exc


MAX_JUMP_S = 10.0
"""Under ``on_bad_row``, a row more than this far [s] ahead of the one before is held until the next row:
if that one goes on from the earlier clock, the jump was a garbled timestamp and is skipped."""


def iter_trace(lines: Iterable[str], source: str = "<stream>",
               on_bad_row: Callable[[TraceFormatError], None] | None = None) -> Iterator[Observation]:
    """Observations from the lines of a trace CSV as they arrive (a file, or a live stream on stdin);
    errors name ``source`` and the line. Raises on a stream that ends before its header. A malformed row
    raises too, unless ``on_bad_row`` is given: then it gets the error and the row is skipped (a live
    HMD stream goes on past one garbled sample, and past a garbled timestamp far ahead, see
    :data:`MAX_JUMP_S`); a bad header always raises."""
    header: _Header | None = None
    last_t = -math.inf
    suspect: tuple[Observation, str] | None = None  # a row far ahead of the last, held until the next confirms it
    for number, line in enumerate(lines, 1):
        if number == 1:
            line = line.removeprefix("\ufeff")  # the UTF-8 byte-order mark .NET and Unity apps write
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        where = f"{source}:{number}"
        if header is None:
            header = _header(line, where)
            continue
        if suspect is not None:  # a time jump: the next row tells whether the jump or the rows before it are wrong
            confirmed = _confirm_jump(suspect, line, where, header, last_t, on_bad_row)
            suspect = None
            if confirmed:
                yield from confirmed
                last_t = confirmed[-1].t
                continue
        try:
            obs = _row(line, where, last_t, *header)
        except TraceFormatError as exc:
            if on_bad_row is None:
                raise
            on_bad_row(exc)
            continue
        if on_bad_row is not None and last_t > -math.inf and obs.t - last_t > MAX_JUMP_S:
            suspect = (obs, where)
            continue
        last_t = obs.t
        yield obs
    if suspect is not None:  # the stream ended on the jump: nothing contradicts it
        yield suspect[0]
    if header is None:
        raise TraceFormatError(f"{source}: no header; expected columns {','.join(TRACE_COLUMNS)}")


def _confirm_jump(suspect: tuple[Observation, str], line: str, where: str, header: _Header, last_t: float,
                  on_bad_row: Callable[[TraceFormatError], None]) -> list[Observation]:
    """The held row far ahead and this one, if this one goes on from the held row's clock; else nothing
    (the held row's jump was garbled: reported and skipped, and this row is read on its own)."""
    jumped, jumped_where = suspect
    try:
        obs = _row(line, where, jumped.t, *header)
    except TraceFormatError:
        on_bad_row(TraceFormatError(f"{jumped_where}: t jumps {jumped.t - last_t:g} s ahead of the row "
                                    f"before ({last_t}) and the rows after it go on from there; skipped"))
        return []
    return [jumped, obs]


class _Header(NamedTuple):
    """A trace's header: its columns, the hands with a point (``right`` always) and those with joints."""

    columns: list[str]
    points: tuple[str, ...]
    joints: tuple[str, ...]
    eyes: bool = False


def _header(line: str, where: str) -> _Header:
    """The header line read, or a TraceFormatError naming ``where`` (missing columns, a partial group)."""
    columns = [c.strip() for c in line.split(",")]
    missing = [c for c in TRACE_COLUMNS if c not in columns]
    if missing:
        raise TraceFormatError(f"{where}: header lacks columns {missing}; expected {','.join(TRACE_COLUMNS)}")
    joints = []
    for side in HANDS:
        names = JOINT_COLUMNS[side]
        present = [c for c in names if c in columns]
        if present and len(present) != len(names):
            lacking = [c for c in names if c not in columns]
            what = "keypoint" if side == "right" else f"{side} keypoint"
            raise TraceFormatError(f"{where}: {what} columns must be all 63 or none; lacks {lacking[:6]}"
                                   f"{' ...' if len(lacking) > 6 else ''}")
        if present:
            joints.append(side)
    left = [c for c in HAND_COLUMNS["left"] if c in columns]
    if left and len(left) != len(LEFT_HAND_COLUMNS):
        raise TraceFormatError(f"{where}: left-hand columns must be all of {list(LEFT_HAND_COLUMNS)} or none, "
                               f"got {left}")
    eyes = [c for c in EYE_COLUMNS if c in columns]
    if eyes and len(eyes) != len(EYE_COLUMNS):
        raise TraceFormatError(f"{where}: eye-gaze columns must be all of {list(EYE_COLUMNS)} or none, got {eyes}")
    return _Header(columns, ("right", "left") if left else ("right",), tuple(joints), bool(eyes))


def _row(line: str, where: str, last_t: float, columns: list[str], points: tuple[str, ...],
         joints: tuple[str, ...], eyes: bool = False) -> Observation:
    """One data row of a trace as an Observation, or a TraceFormatError naming ``where``."""
    try:
        cells = next(csv.reader([line.rstrip("\r\n")]))
    except csv.Error as exc:  # e.g. a stray carriage return inside the row
        raise TraceFormatError(f"{where}: not a CSV row ({exc}): {line.rstrip()!r}") from None
    if len(cells) != len(columns):
        raise TraceFormatError(f"{where}: expected {len(columns)} cells, got {len(cells)}: {line.rstrip()!r}")
    row = dict(zip(columns, cells))
    try:
        t = float(row["t"])
    except ValueError as exc:
        raise TraceFormatError(f"{where}: t must be a number, got {row['t']!r}") from exc
    if not math.isfinite(t) or t < last_t:
        raise TraceFormatError(f"{where}: t must be finite and non-decreasing, got {t} after {last_t}")
    head, gaze = _group(row, "head", where), _group(row, "gaze", where)
    point = {side: _group(row, _POINT_GROUP[side], where) for side in points}
    joint = {side: _group(row, _JOINT_GROUP[side], where) for side in joints}
    joint = {side: None if kp is None else np.reshape(kp, (21, 3)) for side, kp in joint.items()}
    eye = (_group(row, "eye", where), _group(row, "eye_dir", where)) if eyes else (None, None)
    try:
        return Observation(t, point["right"], head, gaze, joint.get("right"), point.get("left"), joint.get("left"), *eye)
    except HairError as exc:
        raise TraceFormatError(f"{where}: {exc}") from exc


def write_trace(path: str | Path, observations: Sequence[Observation]) -> None:
    """Write Observations as a trace CSV (the format :func:`read_trace` reads), with the left-hand,
    keypoint and left-keypoint columns when any observation has them."""
    points = ["right"] + [h for h in HANDS[1:] if any(o.point(h) is not None for o in observations)]
    joints = [h for h in HANDS if any(o.joints(h) is not None for o in observations)]
    eyes = any(o.eye_origin is not None for o in observations)
    header = TRACE_COLUMNS + sum((HAND_COLUMNS[h] for h in points[1:]), ()) + sum((JOINT_COLUMNS[h] for h in joints), ())
    header += EYE_COLUMNS if eyes else ()
    # Every cell is a number or empty, so a row is one format string (the csv module's quoting never
    # applies): several times faster than formatting cell by cell, the same bytes (csv's \r\n rows).
    point, joint = ",".join(["%.6f"] * 3), ",".join(["%.5f"] * len(KEYPOINT_COLUMNS))
    no_point, no_joint = ",,", "," * (len(KEYPOINT_COLUMNS) - 1)
    with atomic_open(path, newline="") as fh:
        fh.write(",".join(header) + "\r\n")
        for o in observations:
            cells = [f"{o.t:.6f}"]
            for p in (o.head, o.gaze, *(o.point(h) for h in points)):
                cells.append(no_point if p is None else point % tuple(p.tolist()))
            for kp in (o.joints(h) for h in joints):
                cells.append(no_joint if kp is None else joint % tuple(kp.ravel().tolist()))
            for p in ((o.eye_origin, o.eye_gaze) if eyes else ()):
                cells.append(no_point if p is None else point % tuple(p.tolist()))
            fh.write(",".join(cells) + "\r\n")


SAME_POINT_M = 0.001
"""Two goals closer than this [m] are one point: a goals file that has them is refused."""


def read_goals(path: str | Path) -> list[Goal]:
    """Read a goals file (.json or .toml): at least one goal, distinct ids, no two at one point."""
    path = Path(path)
    raw = _read(path, "goals file")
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
    _check_goal_set(goals, f"goals file {path}")
    return goals


def _check_goal_set(goals: Sequence[Goal], where: str) -> None:
    """At least one goal, distinct ids, no two at one point (else a TraceFormatError naming ``where``)."""
    if not goals:
        raise TraceFormatError(f"{where} holds no goal (an estimate needs at least one)")
    for i, a in enumerate(goals):
        for b in goals[i + 1:]:
            if a.id == b.id:
                raise TraceFormatError(f"{where}: two goals are called {a.id!r}")
            gap = float(np.linalg.norm(np.asarray(a.position) - np.asarray(b.position)))
            if gap < SAME_POINT_M:
                raise TraceFormatError(f"{where}: goals {a.id!r} and {b.id!r} are {gap * 1000:.2f} mm apart "
                                       f"(at {list(a.position)}): no hand motion can tell them apart")


def write_goals(path: str | Path, goals: Sequence[Goal]) -> None:
    """Write goals as JSON."""
    data = {"goals": [{"id": g.id, "position": [round(x, 6) for x in g.position.tolist()]} for g in goals]}
    atomic_write_text(path, json.dumps(data, indent=2) + "\n")


REACH_COLUMNS = ("t_start", "t_end", "goal")


class LabelledReach(NamedTuple):
    """One labelled reach of a session: its time span [s] and its true goal."""

    t_start: float
    t_end: float
    goal: str


def read_reaches(path: str | Path) -> list[LabelledReach]:
    """Read a reaches file (``t_start,t_end,goal`` rows; ``#`` lines are comments)."""
    path = Path(path)
    text = _read_text(path, "reaches file")
    rows = [(k, line) for k, line in enumerate(text.splitlines(), 1) if line.strip() and not line.lstrip().startswith("#")]
    if not rows or [c.strip() for c in rows[0][1].split(",")] != list(REACH_COLUMNS):
        raise TraceFormatError(f"reaches file {path}: the first line must be the header {','.join(REACH_COLUMNS)}")
    out = []
    for k, line in rows[1:]:
        where = f"reaches file {path}, line {k}"
        try:
            cells = next(csv.reader(io.StringIO(line)))
        except csv.Error as exc:
            raise TraceFormatError(f"{where}: not a CSV row ({exc}): {line!r}") from None
        if len(cells) != 3:
            raise TraceFormatError(f"{where}: expected 3 cells (t_start,t_end,goal), got {len(cells)}: {line!r}")
        try:
            t0, t1 = float(cells[0]), float(cells[1])
        except ValueError:
            raise TraceFormatError(f"{where}: t_start and t_end must be numbers, got {cells[0]!r}, {cells[1]!r}") from None
        if not (math.isfinite(t0) and math.isfinite(t1) and t0 < t1):
            raise TraceFormatError(f"{where}: need finite t_start < t_end, got t_start={t0!r}, t_end={t1!r}")
        goal = cells[2].strip()
        if not goal:
            raise TraceFormatError(f"{where}: goal is empty")
        out.append(LabelledReach(t0, t1, goal))
    return out


def write_reaches(path: str | Path, reaches: Sequence[LabelledReach]) -> Path:
    """Write a reaches file that :func:`read_reaches` reads."""
    path = Path(path)
    with atomic_open(path, newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(REACH_COLUMNS)
        for r in reaches:
            writer.writerow([f"{r.t_start:.6f}", f"{r.t_end:.6f}", r.goal])
    return path
