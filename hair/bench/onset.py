"""Where a benchmark reach fairly begins (:func:`hair.estimation.metrics.onset_index`), for a
:class:`~hair.bench.reaches.Reach` of the suite or of a recorded session."""

from __future__ import annotations

from hair.estimation.metrics import ONSET_SPEED, ONSET_ZONE_M
from hair.estimation.metrics import onset_index as _onset_index

__all__ = ["ONSET_SPEED", "ONSET_ZONE_M", "onset_index"]


def onset_index(reach) -> int:
    """The index into ``reach.observations`` where the reach begins: once the hand has left the goal it
    set off from, or began to move (either hand of a two-hand trace, the one that is tracked)."""
    obs = reach.observations
    hands = [o.hand if o.hand is not None else o.left_hand for o in obs]
    end = len(obs) if reach.end is None else reach.end
    return _onset_index([o.t for o in obs], hands, [g.position for g in reach.goals], reach.start, end)
