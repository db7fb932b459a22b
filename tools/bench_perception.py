"""Perception measured: how far off a user's guess of the arm may be for the referencing to recover it,
how close it gets, what it costs; how close the detected goals are; what a whole survey costs.
Prints Markdown tables for docs/perception.md.

    python tools/bench_perception.py [--trials 20] [--seeds 5]

Referencing: the HMD surveys the paper workcell once (3 mm depth noise); per guess error, ``--trials``
guesses off by exactly that translation (random direction) and rotation (random axis) are refined. A
trial is *right* when the result is within 5 mm and 0.5 degrees of the truth, *refused* when the
referencing raises (it reports its fitness), *wrong* when it returns a pose that is not right — the
one outcome that must not happen.

Goal-point error: the traces of paper_test1..3 replayed through each preset with every goal point moved
by a given distance in a random direction (what an imperfect detection does), scored per reach.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time

import numpy as np

from hair.errors import HairError
from hair.perception import ReferencingError, perturb_pose, reference
from hair.perception.referencing import pose_error
from hair.sim.layout import load_layout
from hair.sim.survey import SurveyConfig, survey
from hair.sim.workcell import Workcell

GUESSES = ((0.02, 2.0, False), (0.05, 5.0, False), (0.10, 10.0, False), (0.15, 15.0, False), (0.20, 20.0, False),
           (0.10, 30.0, False), (0.10, 30.0, True), (0.10, 45.0, True), (0.10, 60.0, True), (0.10, 90.0, True))
"""(translation [m], rotation [deg], upright): upright guesses turn about the vertical only."""


def _true_base(cell: Workcell) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = cell.mount_rot, cell.mount_pos
    return T


def referencing_table(trials: int) -> None:
    cell = Workcell(load_layout("paper_arc"))
    base = survey(cell, SurveyConfig(guess_m=0.0, guess_deg=0.0), np.random.default_rng(0))
    truth = _true_base(cell)
    print(f"referencing ({len(base.cloud)} cloud points, {len(base.model)} model points, {trials} guesses each):\n")
    print("| guess off by | right | refused | wrong | median error | time per referencing |")
    print("| --- | --- | --- | --- | --- | --- |")
    rng = np.random.default_rng(1)
    for off_m, off_deg, upright in GUESSES:
        right = refused = wrong = 0
        errors, times = [], []
        for _ in range(trials):
            guess = perturb_pose(truth, off_m, off_deg, rng, upright=upright)
            t0 = time.perf_counter()
            try:
                fit = reference(base.cloud, base.model, guess, margin=max(0.12, off_m + 0.08))
            except ReferencingError:
                refused += 1
                times.append(time.perf_counter() - t0)
                continue
            times.append(time.perf_counter() - t0)
            dt, dr = pose_error(fit.T_cloud_base, truth)
            if dt < 0.005 and dr < math.radians(0.5):
                right += 1
                errors.append((dt, dr))
            else:
                wrong += 1
        err = (f"{statistics.median(e[0] for e in errors) * 1000:.2f} mm / "
               f"{math.degrees(statistics.median(e[1] for e in errors)):.3f} deg") if errors else "n/a"
        label = f"{off_m * 100:g} cm, {off_deg:g} deg" + (" (upright)" if upright else "")
        print(f"| {label} | {right}/{trials} | {refused} | {wrong} | {err} | {statistics.median(times):.2f} s |")
        sys.stdout.flush()


def detection_table(seeds: int) -> None:
    print(f"\nsurvey (guess off by 5 cm / 5 deg, 3 mm depth noise), {seeds} seeds per layout:\n")
    print("| layout | goals | base error (median) | goal error median / max | survey wall time |")
    print("| --- | --- | --- | --- | --- |")
    for name in ("paper_arc", "table_six"):
        layout = load_layout(name)
        goal_err, base_err, walls = [], [], []
        for seed in range(seeds):
            cell = Workcell(layout)
            t0 = time.perf_counter()
            result = survey(cell, SurveyConfig(), np.random.default_rng(seed))
            walls.append(time.perf_counter() - t0)
            goal_err += list(result.goal_errors(layout).values())
            base_err.append(result.base_error[0])
        goals = f"{statistics.median(goal_err) * 1000:.1f} / {max(goal_err) * 1000:.1f} mm"
        print(f"| {name} | {len(layout.objects)} | {statistics.median(base_err) * 1000:.2f} mm | {goals} | "
              f"{statistics.median(walls):.2f} s |")


def depth_quality_table(seeds: int) -> None:
    print(f"\nsurvey under rougher depth (paper_arc, guess off by 10 cm / 10 deg, {seeds} seeds):\n")
    print("| depth noise | dropout | referenced | base error (median) | goal error median / max |")
    print("| --- | --- | --- | --- | --- |")
    layout = load_layout("paper_arc")
    for noise, dropout in ((0.003, 0.0), (0.01, 0.0), (0.003, 0.3), (0.01, 0.3), (0.02, 0.5)):
        ok, base_err, goal_err = 0, [], []
        for seed in range(seeds):
            config = SurveyConfig(guess_m=0.10, guess_deg=10.0, depth_noise_m=noise, depth_dropout=dropout)
            try:
                result = survey(Workcell(layout), config, np.random.default_rng(seed))
            except HairError:
                continue
            ok += 1
            base_err.append(result.base_error)
            goal_err += list(result.goal_errors(layout).values())
        base = (f"{statistics.median(e[0] for e in base_err) * 1000:.2f} mm / "
                f"{math.degrees(statistics.median(e[1] for e in base_err)):.2f} deg") if base_err else "n/a"
        goals = f"{statistics.median(goal_err) * 1000:.1f} / {max(goal_err) * 1000:.1f} mm" if goal_err else "n/a"
        print(f"| {noise * 1000:g} mm | {dropout:.0%} | {ok}/{seeds} | {base} | {goals} |")


def goal_error_table(seeds: int) -> None:
    from hair.estimation import GoalEstimator
    from hair.estimation.metrics import reach_metrics, score_reaches
    from hair.runner import run_scenario
    from hair.scenario import load_scenario
    from hair.types import Goal

    layout = load_layout("paper_arc")
    runs = [run_scenario(load_scenario(n), seed=0) for n in ("paper_test1", "paper_test2", "paper_test3")]
    motions = [load_scenario(n).motion(layout) for n in ("paper_test1", "paper_test2", "paper_test3")]
    offsets = (0.0, 0.002, 0.005, 0.01, 0.02, 0.04)
    print(f"\ngoal points moved by d in a random direction (paper_test1..3, {seeds} seeds; final accuracy / "
          "median lock fraction / wrong commits over their reaches):\n")
    print("| preset | " + " | ".join(f"d = {d * 1000:g} mm" for d in offsets) + " |")
    print("| --- |" + " --- |" * len(offsets))
    for preset in ("paper", "hair"):
        cells = []
        for d in offsets:
            rows = []
            rng = np.random.default_rng(0)
            for _ in range(seeds if d > 0 else 1):
                for run, motion in zip(runs, motions):
                    goals = []
                    for g in layout.goals:
                        u = rng.normal(size=3)
                        goals.append(Goal(g.id, g.position + d * u / np.linalg.norm(u)))
                    est = GoalEstimator(goals, preset=preset).run(run.observations)
                    rows += score_reaches([e.t for e in est], [e.state for e in est], motion.reaches)
            m = reach_metrics(rows)
            cells.append(f"{m['final_accuracy']:.2f} / {m['median_lock_fraction']:.2f} / {m['wrong_commits']:.2f}")
        print(f"| {preset} | " + " | ".join(cells) + " |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--seeds", type=int, default=5)
    args = parser.parse_args()
    referencing_table(args.trials)
    detection_table(args.seeds)
    depth_quality_table(args.seeds)
    goal_error_table(args.seeds)


if __name__ == "__main__":
    main()
