"""Where commands write: every output path checked before any work starts, every file written atomically.

One rule for every command: an output that cannot be written (its folder is a file, not writable or on a
read-only file system such as /proc; the path is a folder where a file is wanted; an image with a suffix
the plotter cannot write) is refused with one line naming the option and the path, before the work that
would fill it. Files are written under a temporary name beside the target and renamed over it, so an
interrupted write leaves the old file or none, never half of one.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import IO

from hair.errors import InvalidInputError

__all__ = ["RUN_FILES", "atomic_open", "atomic_write_text", "check_output_dir", "check_output_file", "prepare_run_dir"]

_UMASK = os.umask(0)
os.umask(_UMASK)

RUN_FILES = ("summary.json", "estimates.csv", "trace.csv", "goals.json", "reaches.csv", "recording.rrd", "cue.wav")
"""The files a run folder holds (``hair run --out``)."""


def _writable_folder(folder: Path, what: str, path: Path) -> None:
    """The folder ``path`` goes into is, or can be made, a writable folder; else an error naming ``what``."""
    probe = folder
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if not probe.is_dir():
        raise InvalidInputError(f"{what} {path}: {probe} is a file, not a folder")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise InvalidInputError(f"{what} {path}: cannot write in {probe}")
    try:  # os.access says yes on /proc and read-only mounts for root: try for real
        with tempfile.TemporaryFile(dir=probe):
            pass
    except OSError as exc:
        raise InvalidInputError(f"{what} {path}: cannot write in {probe} ({exc.strerror or exc})") from None


def check_output_file(path: str | Path, what: str, suffixes: Sequence[str] | None = None) -> Path:
    """``path`` as a Path if a file can be written there (see the module), else an InvalidInputError
    naming ``what`` (the option, e.g. ``-o``). ``suffixes``: the file endings allowed (e.g. image formats)."""
    p = Path(path)
    if p.is_dir():
        raise InvalidInputError(f"{what} {p}: is a folder; give a file name")
    if suffixes is not None and p.suffix.lower() not in suffixes:
        raise InvalidInputError(f"{what} {p}: the file must end in one of {', '.join(suffixes)}, got {p.suffix or 'none'!r}")
    _writable_folder(p.parent if str(p.parent) else Path("."), what, p)
    return p


def check_output_dir(path: str | Path, what: str) -> Path:
    """``path`` as a Path if it is, or can be made, a writable folder, else an InvalidInputError."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise InvalidInputError(f"{what} {p}: is a file, not a folder")
    _writable_folder(p, what, p)
    return p


def prepare_run_dir(path: str | Path, what: str = "--out", force: bool = False) -> Path:
    """A run folder checked (:func:`check_output_dir`) and free of another run's files: one that holds
    any of :data:`RUN_FILES` is refused (the old trace or recording would mix with the new run's, and
    ``hair bench quality --sessions`` would score them) unless ``force``, which deletes those files first."""
    p = check_output_dir(path, what)
    old = [name for name in RUN_FILES if (p / name).exists()]
    if old and not force:
        raise InvalidInputError(f"{what} {p}: holds another run's files ({', '.join(old)}); give another folder, "
                                "or --force to clear them first")
    for name in old:
        target = p / name
        shutil.rmtree(target) if target.is_dir() else target.unlink()
    return p


@contextlib.contextmanager
def atomic_open(path: str | Path, mode: str = "w", newline: str | None = None) -> Iterator[IO]:
    """Open a temporary file beside ``path`` for writing; on a clean exit it is renamed over ``path``, on
    an error (or Ctrl-C) removed, leaving the old file as it was."""
    p = Path(path)
    if str(p.parent):
        p.parent.mkdir(parents=True, exist_ok=True)  # a checked output path's folder may not exist yet
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".part", dir=p.parent if str(p.parent) else ".")
    try:
        with os.fdopen(fd, mode, newline=newline) as fh:
            yield fh
        os.chmod(tmp, 0o666 & ~_UMASK)  # as open() would have made it, not mkstemp's 0600
        os.replace(tmp, p)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def atomic_write_text(path: str | Path, text: str) -> Path:
    """``Path.write_text`` done atomically (:func:`atomic_open`)."""
    with atomic_open(path) as fh:
        fh.write(text)
    return Path(path)
