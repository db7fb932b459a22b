"""Pointing in the workcell, as people point (issue 36): the scripted worker lines the index fingertip up
with the target from the eyes, with real pointing's spread, and HAIR casts the eye-fingertip ray.

    python tools/bench_pointing.py [--seeds 0-19]

1. ``point_goal`` over the seeds: whether the arm goes to each goal pointed at (the robot's "chosen ...
   pointed at" events), and per aim (each pointing is aimed, then aimed again after 1.2 s) the angle of the eye-fingertip ray and of the finger's axis off
   the target, and the goal each ray names (:func:`hair.estimation.actions.pointed_goal`).
2. Pointing between two goals closer together than the gate (table_six's three pairs 10.7-12.8 degrees
   apart as seen from the eyes): how often a goal is named while the worker points at their midpoint.

Writes docs/pointing.json; docs/robot.md shows it.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hair.bench.reaches import parse_seeds
from hair.estimation.actions import POINT_GATE_DEG, pointed_goal, pointing_ray
from hair.runner import run_scenario
from hair.scenario import Scenario, load_scenario
from hair.sim.layout import load_layout

PAIRS = (("cylinder_left", "capsule_far_left"), ("cube_centre", "ellipsoid_far"), ("sphere_right", "box_far_right"))
POINTINGS = ((4.8, "sphere"), (9.6, "cylinder"))  # point_goal: each pointing's end, and its goal
AIMS = ((3.0, "sphere", "first"), (4.3, "sphere", "kept"), (7.8, "cylinder", "first"), (9.1, "cylinder", "kept"))
"""A time in each aim's hold: the first aim, and the one kept after the re-aim (the nearer of the two)."""


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)), -1.0, 1.0))))


def point_goal(seed: int) -> dict:
    result = run_scenario(load_scenario("point_goal"), seed=seed, record=False)
    goals = {o.name: np.array(o.grasp_point) for o in load_layout("paper_arc").objects}
    events = result.summary["robot"]["events"]
    rows, pointed = [], []
    for t, goal in POINTINGS:  # the goal the arm last chose by the end of each pointing
        chosen = [g for at, kind, g, _ in events if kind == "chosen" and at <= t]
        pointed.append(chosen[-1] if chosen else None)
    for t, goal, aim in AIMS:
        o = min(result.observations, key=lambda x: abs(x.t - t))
        kp = o.keypoints
        rows.append({"goal": goal, "aim": aim, "eye_ray_deg": _angle(kp[8] - o.head, goals[goal] - o.head),
                     "finger_axis_deg": _angle(kp[8] - kp[5], goals[goal] - kp[8]),
                     "eye_ray_names": pointed_goal(pointing_ray(kp, o.head), goals),
                     "finger_ray_names": pointed_goal(pointing_ray(kp, ray="finger"), goals)})
    return {"seed": seed, "arm_went_to": pointed, "pointings": rows}


def between(seed: int) -> list[dict]:
    layout = load_layout("table_six")
    points = {o.name: np.array(o.grasp_point) for o in layout.objects}

    def script(s):
        s.hold(0.3)
        for a, b in PAIRS:
            s.point_at(0.5 * (points[a] + points[b]), duration=1.0).hold(1.0)
            s.retract(0.8).hold(0.3)

    scenario = Scenario("point_between", "Pointing between two close goals.", layout="table_six", script=script)
    result = run_scenario(scenario, seed=seed, record=False)
    out, t = [], 0.3
    for a, b in PAIRS:
        named = set()
        for act in result.actions["right"]:
            if t + 1.0 <= act.t <= t + 2.0 and act.label == "point":
                named.add(pointed_goal(act.ray, points))
        out.append({"seed": seed, "pair": [a, b], "named": sorted(str(x) for x in named)})
        t += 3.1
    return out


def figure(path: Path) -> Path:
    """The two rays on one real-like pose: the eye at the HMD, the fingertip 0.6 m out on the line to a
    target 2 m away (the real study's targets were 1.5-3.5 m away), the finger 20 degrees above that line
    (the median finger-axis error of real pointing)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    head, target = np.array([0.0, 0.0, 1.6]), np.array([2.0, 0.0, 1.1])
    line = (target - head) / np.linalg.norm(target - head)
    up = np.cross(np.cross(line, [0.0, 0.0, 1.0]), line)
    up /= np.linalg.norm(up)
    tip = head + 0.6 * line
    axis = np.cos(np.radians(20)) * line + np.sin(np.radians(20)) * up
    kp = np.full((21, 3), np.nan)
    kp[8], kp[5] = tip, tip - 0.09 * axis
    fig, ax = plt.subplots(figsize=(8.0, 3.6))
    for ray, colour, name in ((pointing_ray(kp, head), "tab:green", "eye-fingertip ray (HAIR's)"),
                              (pointing_ray(kp, ray="finger"), "tab:red", "finger-axis ray")):
        end = ray[0] + 2.3 * ray[1]
        ax.plot([ray[0][0], end[0]], [ray[0][2], end[2]], color=colour, label=name)
    ax.plot([kp[5][0], kp[8][0]], [kp[5][2], kp[8][2]], color="black", linewidth=4, label="index finger (MCP to tip)")
    ax.scatter([head[0]], [head[2]], s=80, color="tab:blue", label="HMD (the eye)", zorder=3)
    ax.scatter([target[0]], [target[2]], s=120, marker="*", color="gold", edgecolor="black", label="target", zorder=3)
    ax.set_xlabel("forward [m]")
    ax.set_ylabel("height [m]")
    ax.set_aspect("equal")
    ax.legend(loc="lower left", fontsize=8)
    ax.set_title("Pointing as people point: the finger's axis misses by 20 degrees, the eye-fingertip ray hits", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0-19")
    args = parser.parse_args()
    seeds = parse_seeds(args.seeds)
    runs, mids = [], []
    for seed in seeds:
        runs.append(point_goal(seed))
        mids += between(seed)
        print(f"seed {seed}: arm went to {runs[-1]['arm_went_to']}", file=sys.stderr)
    summary = {"seeds": f"{seeds[0]}-{seeds[-1]}", "runs": len(runs),
               "point_goal_runs_going_to_both_pointed_goals": sum(r["arm_went_to"] == ["sphere", "cylinder"] for r in runs)}
    for aim in ("first", "kept"):
        pointings = [p for r in runs for p in r["pointings"] if p["aim"] == aim]
        eye, finger = [p["eye_ray_deg"] for p in pointings], [p["finger_axis_deg"] for p in pointings]
        summary[f"{aim}_aims"] = {
            "aims": len(pointings),
            "eye_ray_deg_median": round(float(np.median(eye)), 2), "eye_ray_deg_p90": round(float(np.percentile(eye, 90)), 2),
            "finger_axis_deg_median": round(float(np.median(finger)), 2),
            "finger_axis_deg_p90": round(float(np.percentile(finger, 90)), 2),
            "eye_ray_names_the_goal": sum(p["eye_ray_names"] == p["goal"] for p in pointings),
            "finger_ray_names_the_goal": sum(p["finger_ray_names"] == p["goal"] for p in pointings)}
    summary |= {
        "between_pointings": len(mids),
        "between_pointings_naming_a_goal": sum(any(n != "None" for n in m["named"]) for m in mids),
        "gate_deg": POINT_GATE_DEG}
    print(f"wrote {figure(ROOT / 'docs' / 'pointing_rays.png')}")
    path = ROOT / "docs" / "pointing.json"
    path.write_text(json.dumps({"summary": summary, "point_goal": runs, "between": mids}, indent=1) + "\n")
    print(json.dumps(summary, indent=1))
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
