"""A run's arm as its controller would measure it: ``arm.csv`` beside the trace, one row per HMD sample
(``t``, joint angles ``q1``-``q6`` [rad], speeds ``dq1``-``dq6`` [rad/s]; the UR5's joint order).

``hair run`` writes it for a run with an arm; ``hair live send RUN --arm`` sends each row with its
trace's frame, standing in for a real arm's robot bridge, to a ``hair live`` that guards a real arm
(``--robot B --safety MODE``, or ``--cell NAME --arm measured``).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hair.errors import InvalidInputError
from hair.formats.outputs import atomic_open

__all__ = ["ARM_COLUMNS", "read_arm_states", "write_arm_states"]

ARM_COLUMNS = ("t", *(f"q{k}" for k in range(1, 7)), *(f"dq{k}" for k in range(1, 7)))


def write_arm_states(path: str | Path, states: Sequence[tuple[float, np.ndarray, np.ndarray]]) -> None:
    """Write (t, q, dq) rows as ``arm.csv``."""
    row = ",".join(["%.6f"] * 13)
    with atomic_open(path, newline="") as fh:
        fh.write(",".join(ARM_COLUMNS) + "\r\n")
        for t, q, dq in states:
            fh.write(row % (t, *np.asarray(q, float).tolist(), *np.asarray(dq, float).tolist()) + "\r\n")


def read_arm_states(path: str | Path) -> list[tuple[float, np.ndarray, np.ndarray]]:
    """The (t, q, dq) rows of an ``arm.csv``; a missing column, a bad number or a time going back is an
    error naming the file, the row and the column."""
    path = Path(path)
    try:
        with path.open(newline="") as fh:
            rows = list(csv.DictReader(fh))
    except OSError as exc:
        raise InvalidInputError(f"cannot read the arm states {path}: {exc.strerror}") from None
    missing = [c for c in ARM_COLUMNS if rows and c not in rows[0]]
    if not rows or missing:
        raise InvalidInputError(f"{path}: an arm states file needs the columns {list(ARM_COLUMNS)}"
                                + (f"; missing {missing}" if missing else " and at least one row"))
    out, last = [], -math.inf
    for k, row in enumerate(rows, start=2):
        values = []
        for column in ARM_COLUMNS:
            try:
                values.append(float(row[column]))
            except (TypeError, ValueError):
                raise InvalidInputError(f"{path}, row {k}: {column} must be a number, got {row[column]!r}") from None
            if not math.isfinite(values[-1]):
                raise InvalidInputError(f"{path}, row {k}: {column} must be finite, got {row[column]!r}")
        if values[0] < last:
            raise InvalidInputError(f"{path}, row {k}: t goes back ({values[0]} after {last})")
        last = values[0]
        out.append((values[0], np.array(values[1:7]), np.array(values[7:13])))
    return out
