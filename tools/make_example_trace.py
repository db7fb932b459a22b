"""Write the bundled example trace: a hand sweeping cylinder -> cube -> sphere, the head following.

The worker stands at the origin facing +x; the three goals lie on a 0.5 m arc at table height, 60 degrees
apart, left to right as the worker sees them. Each reach is a minimum-jerk path of 1.2 s, followed by a
0.6 s hold; the gaze turns to the next goal 0.3 s before the hand sets off; hand tracking is lost for
0.25 s while the hand rests on the sphere. Hand noise 1 mm, seeded.

    python tools/make_example_trace.py [--out scenarios/traces]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from hair.formats.trace import write_goals, write_trace
from hair.types import Goal, Observation

RATE_HZ = 60.0
HEAD = np.array([0.0, 0.0, 1.5])
REST = np.array([0.15, -0.2, 0.95])
REACH_S, HOLD_S, LEAD_S = 1.2, 0.6, 0.3
LOST = (4.95, 5.2)


def _min_jerk(s: float) -> float:
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def example(seed: int = 0) -> tuple[list[Goal], list[Observation]]:
    rng = np.random.default_rng(seed)
    names, angles = ("cylinder", "cube", "sphere"), np.radians([60.0, 0.0, -60.0])
    goals = [Goal(n, [0.5 * np.cos(a), 0.5 * np.sin(a), 0.85]) for n, a in zip(names, angles)]
    points = [REST] + [g.position for g in goals]
    starts = 0.5 + (REACH_S + HOLD_S) * np.arange(len(goals))
    end = starts[-1] + REACH_S + 1.0
    observations = []
    for k in range(int(end * RATE_HZ)):
        t = k / RATE_HZ
        j = int(np.searchsorted(starts, t, side="right")) - 1  # reach under way (or -1 before the first)
        if j < 0:
            hand = REST
        else:
            s = min(1.0, (t - starts[j]) / REACH_S)
            hand = points[j] + (points[j + 1] - points[j]) * _min_jerk(s)
        target = points[1 + max(0, int(np.searchsorted(starts - LEAD_S, t, side="right")) - 1)]
        gaze = (target - HEAD) / np.linalg.norm(target - HEAD)
        lost = LOST[0] <= t < LOST[1]
        observations.append(Observation(t, None if lost else hand + rng.normal(0.0, 0.001, 3), HEAD, gaze))
    return goals, observations


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="scenarios/traces", help="output folder")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    goals, observations = example(args.seed)
    write_goals(out / "sweep_goals.json", goals)
    write_trace(out / "sweep.csv", observations)
    print(f"wrote {out / 'sweep.csv'} ({len(observations)} samples) and {out / 'sweep_goals.json'}")


if __name__ == "__main__":
    main()
