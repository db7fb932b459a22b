"""What the arm does over time: a sequence of trajectories, each starting at a known time.

The real arm follows ``state(t)``; the ghost shows ``state(t + preview)``, the motion the real arm will
make ``preview`` seconds later. A new trajectory replaces everything scheduled from its start on.
"""

from __future__ import annotations

import bisect

from hair.robot.planning import JointState, JointTrajectory

__all__ = ["ArmSchedule", "Hold"]


class Hold:
    """Standing still at ``q``: the trajectory interface with duration 0."""

    kind = "hold"
    duration = 0.0

    def __init__(self, state: JointState) -> None:
        self.final = JointState.at_rest(state.q)

    def at(self, t: float) -> JointState:
        return self.final


class ArmSchedule:
    """Trajectories keyed by start time [s]; between two starts the earlier one runs (or holds its end)."""

    def __init__(self, start: JointState) -> None:
        self._starts: list[float] = [0.0]
        self._segments: list[JointTrajectory | Hold] = [Hold(start)]

    def _index(self, t: float) -> int:
        return max(0, bisect.bisect_right(self._starts, t) - 1)

    def state(self, t: float) -> JointState:
        k = self._index(t)
        return self._segments[k].at(t - self._starts[k])

    def segment(self, t: float) -> tuple[float, JointTrajectory | Hold]:
        """The trajectory running at ``t`` and its start time."""
        k = self._index(t)
        return self._starts[k], self._segments[k]

    def after(self, t: float) -> list[tuple[float, JointTrajectory | Hold]]:
        """The trajectories scheduled to start after ``t``, with their start times."""
        k = bisect.bisect_right(self._starts, t)
        return list(zip(self._starts[k:], self._segments[k:]))

    def end_time(self) -> float:
        """When the last scheduled trajectory ends (the arm is at rest from then on)."""
        return self._starts[-1] + self._segments[-1].duration

    def final(self) -> JointState:
        return self._segments[-1].final

    def schedule(self, t0: float, trajectory: JointTrajectory | Hold) -> None:
        """Run ``trajectory`` from ``t0``, dropping whatever was scheduled to start at or after ``t0``."""
        k = bisect.bisect_left(self._starts, t0)
        del self._starts[k:], self._segments[k:]
        if not self._starts:
            self._starts, self._segments = [0.0], [Hold(trajectory.at(0.0))]
        self._starts.append(t0)
        self._segments.append(trajectory)
        # Keep memory flat over long runs: segments that ended before the one now running can go.
        while len(self._starts) > 2 and self._starts[1] <= t0 - 60.0:
            del self._starts[0], self._segments[0]
