"""Recordings of any kind the project reads, as labelled session folders: what ``hair calibrate`` fits to.

A recording is one of:

- a session folder (trace.csv and goals.json, with or without reaches.csv), or a folder holding such
  folders at any depth (``hair import`` output, ``hair live --record`` sessions, ``tools/bench_real.py``);
- a Vicon CSV export (its first line ``Objects``) or a BVH file, imported as ``hair import`` does (goals
  where the hands rest, reaches labelled by the rests);
- a trace CSV (``hair run``'s trace.csv, a live recording) with the goals given.

A session without reaches.csv is labelled as ``hair import`` labels (:func:`hair.bench.labels.label_reaches`,
with the same :class:`~hair.importers.session.SessionOptions`). Nothing is written beside the user's files: every session to score is
made (or linked) under ``workdir``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path

from hair.bench.labels import label_reaches
from hair.errors import InvalidInputError, TraceFormatError
from hair.formats.trace import read_goals, read_trace, write_goals, write_reaches, write_trace
from hair.importers.names import DEFAULT_HANDS
from hair.importers.session import SessionOptions, import_sessions
from hair.types import Goal

__all__ = ["recorded_sessions"]

MOTION_SUFFIXES = (".bvh",)


def _is_vicon(path: Path) -> bool:
    with open(path, encoding="utf-8-sig", errors="replace") as f:  # Vicon writes a byte-order mark
        return f.readline().strip().strip(",").lower() == "objects"


def _labelled(folder: Path, out: Path, goals: Sequence[Goal] | None, options: SessionOptions) -> Path:
    """``folder`` as a labelled session: itself if it has reaches.csv, else a copy under ``out`` with its
    reaches labelled from the hand's rests."""
    if (folder / "reaches.csv").exists() and goals is None:
        return folder
    trace = read_trace(folder / "trace.csv") if folder.is_dir() else read_trace(folder)
    if goals is None:
        goals = read_goals(folder / "goals.json")
    out.mkdir(parents=True)
    write_trace(out / "trace.csv", trace)
    write_goals(out / "goals.json", goals)
    write_reaches(out / "reaches.csv", label_reaches(trace, goals, near_m=options.near_m, speed_on=options.speed_on,
                                                          stop_speed=options.stop_speed))
    return out


def recorded_sessions(paths: Sequence[str | Path], workdir: str | Path, goals: str | Path | None = None,
                      options: SessionOptions | None = None, head: bool = True, hand: str = "both") -> list[Path]:
    """Session folders with labelled reaches for each recording in ``paths`` (see the module's text), in
    order; ``goals``: a goals file for trace CSVs and motion files (else motion files get the goals where
    the hands rested, found over all of them together). Motion files are read with the head as the HMD
    (``head``) and ``hand`` (``right``, ``left`` or ``both``), resampled to ``options.rate``.

    Raises:
        TraceFormatError: a path that is none of the recordings above, or a trace without its goals.
    """
    work, options = Path(workdir), options or SessionOptions()
    given = read_goals(goals) if goals is not None else None
    out: list[Path] = []
    motions = []
    for k, path in enumerate(map(Path, paths)):
        if path.is_dir():
            found = sorted({p.parent for p in path.rglob("trace.csv")})
            if not found:
                raise TraceFormatError(f"{path}: no session in it (a folder with trace.csv and goals.json)")
            out += [_labelled(f, work / f"session-{k}-{j}", None, options) for j, f in enumerate(found)]
        elif not path.is_file():
            raise TraceFormatError(f"{path}: no such recording")
        elif path.suffix.lower() in MOTION_SUFFIXES or (path.suffix.lower() == ".csv" and _is_vicon(path)):
            motions.append((f"{k}-{path.stem}", _read_motion(path, head, hand)))
        elif path.suffix.lower() == ".csv":
            if given is None:
                raise TraceFormatError(f"{path}: a trace needs its goals: give --goals FILE")
            out.append(_labelled(path, work / f"trace-{k}", given, options))
        else:
            raise TraceFormatError(f"{path}: not a recording hair reads (a session folder, a Vicon .csv, a .bvh, "
                                   f"or a trace .csv with --goals)")
    if motions:
        imported = work / "imported"
        opts = options if goals is None else dataclasses.replace(options, goals=str(goals))
        _, reaches = import_sessions(motions, imported, opts)
        out += [imported / name for name in reaches]
    return out


def _read_motion(path: Path, head: bool, hand: str):
    """A Vicon or BVH file as a Motion, with the head and the hands asked for."""
    if hand not in ("right", "left", "both"):
        raise InvalidInputError(f"hand must be right, left or both, got {hand!r}")
    hands = None if hand == "both" else {hand: DEFAULT_HANDS[hand]}
    kwargs = {"head": "head" if head else "", "hands": hands}
    if path.suffix.lower() == ".bvh":
        from hair.importers.bvh import read_bvh

        return read_bvh(path, **kwargs)
    from hair.importers.vicon import read_vicon

    return read_vicon(path, **kwargs)
