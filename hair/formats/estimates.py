"""The estimate table: one row per HMD sample with the state, φ, every state's probability, the hand the
estimate is for (two hands) and each hand's action, as ``hair run`` and ``hair estimate`` write it."""

from __future__ import annotations

import csv
from collections.abc import Mapping, Sequence
from pathlib import Path

from hair.errors import HairError
from hair.formats.outputs import atomic_open, atomic_write_text
from hair.types import HANDS, Action, Estimate

__all__ = ["ACTION_COLUMNS", "estimate_header", "estimate_row", "write_estimates"]

ACTION_COLUMNS = {"right": "action", "left": "left_action"}
"""The action column of each hand (:data:`~hair.types.HANDS`)."""


def estimate_header(labels: Sequence[str], actions: Sequence[str] = (), hand: bool = False) -> list[str]:
    """Columns of the estimate table: t, updated, state, phi, p_<state> for every state, the hand the
    estimate is for (two-hand estimates), and a column per hand in ``actions`` with that hand's action
    (:data:`ACTION_COLUMNS`: ``action`` the right or only hand's, ``left_action`` the left's)."""
    return (["t", "updated", "state", "phi", *(f"p_{lab}" for lab in labels)] + (["hand"] if hand else [])
            + [ACTION_COLUMNS[h] for h in HANDS if h in actions])


def estimate_row(e: Estimate, actions: Mapping[str, Action] | None = None) -> list[str]:
    """One row of the estimate table (see :func:`estimate_header`; the hand column when ``e.hand`` is set,
    the action of each hand in ``actions``)."""
    row = [f"{e.t:.6f}", int(e.updated), e.state, f"{e.phi:.6f}", *(f"{p:.6f}" for p in e.probs)]
    if e.hand is not None:
        row.append(e.hand)
    return row + [actions[h].label for h in HANDS if actions and h in actions]


def write_estimates(path: str | Path, estimates: Sequence[Estimate],
                    actions: Mapping[str, Sequence[Action]] | None = None,
                    params_version: Sequence[int] | None = None) -> None:
    """Per-sample estimate table (:func:`estimate_header`); ``actions`` by hand (``right``, ``left``), one
    per estimate each, add a column per hand; ``params_version`` (an adapting estimator's, one per
    estimate) adds the column ``params``: how many changes of parameters were in force (0: the preset's)."""
    if not estimates:
        atomic_write_text(path, "t,updated,state,phi\n")
        return
    actions = {h: acts for h, acts in (actions or {}).items() if acts}
    for side, acts in actions.items():
        if side not in HANDS:
            raise HairError(f"actions: hands must be among {list(HANDS)}, got {side!r}")
        if len(acts) != len(estimates):
            raise HairError(f"{len(acts)} {'' if side == 'right' else side + ' '}actions for {len(estimates)} estimates")
    if params_version is not None and len(params_version) != len(estimates):
        raise HairError(f"{len(params_version)} parameter versions for {len(estimates)} estimates")
    labels = estimates[0].labels
    with atomic_open(path, newline="") as fh:
        writer = csv.writer(fh)
        extra = ["params"] if params_version is not None else []
        writer.writerow(estimate_header(labels, tuple(actions), estimates[0].hand is not None) + extra)
        for k, e in enumerate(estimates):
            if e.labels != labels:
                raise HairError(f"estimates at t={e.t} have states {e.labels}, the table has {labels}")
            row = estimate_row(e, {h: acts[k] for h, acts in actions.items()})
            writer.writerow(row + ([params_version[k]] if params_version is not None else []))
