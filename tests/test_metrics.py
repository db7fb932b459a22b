"""The measures of an estimator on hand-made state sequences."""

import pytest

from hair.estimation.metrics import (
    Segment,
    lock_fraction,
    remove_blips,
    state_segments,
    wrong_commit,
)


@pytest.mark.parametrize(
    "states, expected",
    [
        (["unknown", "unknown", "a", "a"], 0.5),  # locks at sample 2 of 4
        (["a", "a", "a", "a"], 0.0),
        (["a", "unknown", "a", "a"], 0.5),  # leaving the goal resets the lock
        (["a", "a", "a", "b"], 1.0),  # wrong at the end: never locked
        ([], 1.0),
    ],
)
def test_lock_fraction(states, expected):
    assert lock_fraction(states, "a") == expected


def test_wrong_commit_ignores_unknown_and_irrational():
    assert not wrong_commit(["unknown", "irrational", "a"], "a")
    assert wrong_commit(["unknown", "b", "a"], "a")


def test_segments_and_blips():
    segs = state_segments([0.0, 0.1, 0.2, 0.3, 0.4], ["u", "u", "a", "u", "u"])
    assert segs == [Segment(0.0, 0.2, "u"), Segment(0.2, 0.3, "a"), Segment(0.3, 0.4, "u")]
    assert remove_blips(segs, 0.15) == [Segment(0.0, 0.4, "u")]
