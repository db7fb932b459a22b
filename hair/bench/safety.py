"""The safety benchmark: behaviours x safety modes x scenarios x seeds, each a headless run, and what
ISO/TS 15066 and the throughput say of them (docs/safety.md).

``ignore`` with the layer off is the unsafe reference: the same arm, blind to the worker and unguarded.
Everything else runs with the layer on (``stop`` or ``scale``), and the benchmark checks the claims of
docs/safety.md: no contact and no violation with the layer on, ``yield`` working faster than ``ignore``
under the same layer (intention pays in throughput), ``scale`` faster than ``stop``.
"""

from __future__ import annotations

import dataclasses
import statistics
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from hair.errors import InvalidInputError
from hair.parallel import fork_map
from hair.progress import Progress

__all__ = ["CONFIGS", "SCENARIOS", "SSM_SCENARIOS", "bench_safety", "plot_safety", "run_one", "summarise_safety"]

CONFIGS = (("ignore", "off"), ("yield", "stop"), ("yield", "scale"), ("ignore", "stop"), ("ignore", "scale"))
"""(behaviour, safety mode): the unsafe reference first."""
SSM_SCENARIOS = ("ssm_reach_across", "ssm_shared_goal", "ssm_lunge")
"""The shared bench's scenarios, where the arm has work it can do under the layer: throughput is judged on these."""
SCENARIOS = SSM_SCENARIOS + ("yield_random", "flinch", "stop_gesture", "two_hands_yield")
"""Every scenario of the benchmark: the shared bench's and the paper cell's (where the layer has to keep
the arm nearly still: the cell is smaller than the protective distance)."""
MEASURES = ("throughput_per_min", "goals_reached", "violations", "contacts", "least_margin_m", "least_true_margin_m",
            "least_moving_margin_m",
            "least_separation_m", "least_hand_arm_distance_m", "protective_stops", "time_stopped_s", "time_slowed_s",
            "layer_cost_us_mean", "layer_cost_us_p95")


def run_one(task: tuple[str, str, str, int]) -> dict[str, Any]:
    """One run (scenario, behaviour, mode, seed), headless and unrecorded: its row of the table."""
    from hair.runner import run_scenario
    from hair.scenario import load_scenario

    name, behaviour, mode, seed = task
    scenario = load_scenario(name)
    scenario = dataclasses.replace(scenario, robot=dataclasses.replace(scenario.robot, behaviour=behaviour))
    summary = run_scenario(scenario, seed=seed, record=False, safety=mode).summary
    row: dict[str, Any] = {"scenario": name, "behaviour": behaviour, "mode": mode, "seed": seed}
    row.update({k: summary["safety"][k] for k in MEASURES})
    row["conflicts"] = summary["robot"]["conflicts"]
    row["real_time_factor"] = summary["real_time_factor"]
    row["sim_time_s"] = summary["sim_time_s"]
    return row


def bench_safety(scenarios: Sequence[str] = SCENARIOS, seeds: Sequence[int] = range(20),
                 configs: Sequence[tuple[str, str]] = CONFIGS, jobs: int = 1, progress: bool = False) -> list[dict[str, Any]]:
    """Every (scenario, behaviour, mode, seed), in that order, on ``jobs`` processes."""
    from hair.robot.safety import MODES
    from hair.robot.supervisor import BEHAVIOURS
    from hair.scenario import load_scenario

    for behaviour, mode in configs:
        if behaviour not in BEHAVIOURS or mode not in MODES:
            raise InvalidInputError(f"config {behaviour}/{mode}: behaviour must be one of {list(BEHAVIOURS)}, "
                                    f"mode one of {list(MODES)}")
    for name in scenarios:
        if load_scenario(name).robot is None:
            raise InvalidInputError(f"scenario {name!r} has no arm to guard")
    tasks = [(name, b, m, int(seed)) for name in scenarios for b, m in configs for seed in seeds]
    if not tasks:
        raise InvalidInputError("nothing to run: no scenarios, configs or seeds")
    bar = Progress(len(tasks), "runs", show=progress)
    rows: list[dict[str, Any]] = []
    for row in fork_map(run_one, tasks, jobs, maxtasksperchild=50):
        rows.append(row)
        bar.update(len(rows))
    return rows


def _mean(rows, key) -> float:
    values = [r[key] for r in rows if r[key] is not None]
    return statistics.fmean(values) if values else float("nan")


def summarise_safety(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Per (behaviour, mode): runs, contacts, violations, least margins and distances, time stopped and
    slowed, throughput (mean over the shared bench's runs) and the layer's cost; then the targets."""
    configs = list(dict.fromkeys((r["behaviour"], r["mode"]) for r in rows))
    table = []
    for behaviour, mode in configs:
        mine = [r for r in rows if r["behaviour"] == behaviour and r["mode"] == mode]
        ssm = [r for r in mine if r["scenario"] in SSM_SCENARIOS]
        table.append({
            "behaviour": behaviour, "mode": mode, "runs": len(mine),
            "contacts": sum(r["contacts"] for r in mine), "violations": sum(r["violations"] for r in mine),
            "runs_with_contact": sum(1 for r in mine if r["contacts"]),
            "least_true_margin_m": min(r["least_true_margin_m"] for r in mine),
            "least_moving_margin_m": min((r["least_moving_margin_m"] for r in mine
                                          if r["least_moving_margin_m"] is not None), default=None),
            "least_separation_m": min(r["least_separation_m"] for r in mine),
            "least_hand_arm_distance_m": min(r["least_hand_arm_distance_m"] for r in mine),
            "protective_stops": sum(r["protective_stops"] for r in mine),
            "time_stopped_s": round(_mean(mine, "time_stopped_s"), 3),
            "time_slowed_s": round(_mean(mine, "time_slowed_s"), 3),
            "throughput_per_min": round(_mean(ssm, "throughput_per_min"), 3),
            "throughput_all_per_min": round(_mean(mine, "throughput_per_min"), 3),
            "layer_cost_us_mean": round(_mean(mine, "layer_cost_us_mean"), 1),
            "layer_cost_us_p95": round(_mean(mine, "layer_cost_us_p95"), 1),
            "real_time_factor": round(_mean(mine, "real_time_factor"), 2),
        })
    by = {(r["behaviour"], r["mode"]): r for r in table}
    targets: dict[str, Any] = {}
    guarded = [r for r in rows if r["mode"] != "off"]
    targets["zero_contacts_and_violations_with_the_layer"] = {
        "contacts": sum(r["contacts"] for r in guarded), "violations": sum(r["violations"] for r in guarded),
        "met": all(r["contacts"] == 0 and r["violations"] == 0 for r in guarded)}
    for mode in ("stop", "scale"):
        y, i = by.get(("yield", mode)), by.get(("ignore", mode))
        if y and i:
            ratio = y["throughput_per_min"] / i["throughput_per_min"] if i["throughput_per_min"] > 0 else float("inf")
            targets[f"yield_over_ignore_{mode}"] = {"ratio": round(ratio, 3), "met": ratio >= 1.3}
    for behaviour in ("yield", "ignore"):
        st, sc = by.get((behaviour, "stop")), by.get((behaviour, "scale"))
        if st and sc:
            targets[f"scale_over_stop_{behaviour}"] = {"stop": st["throughput_per_min"], "scale": sc["throughput_per_min"],
                                                       "met": sc["throughput_per_min"] > st["throughput_per_min"]}
    costs = [r["layer_cost_us_mean"] for r in guarded]
    targets["layer_cost_us_per_sample"] = {"mean": round(statistics.fmean(costs), 1) if costs else None,
                                           "max_run_mean": max(costs) if costs else None,
                                           "met": bool(costs) and statistics.fmean(costs) <= 50.0}
    return {"configs": table, "targets": targets}


def plot_safety(rows: Sequence[dict[str, Any]], path: str | Path) -> Path:
    """Throughput against the least margin while the arm moved outside a protective stop (from the true
    poses; negative is a violation), one point per run of the shared bench, a colour per config."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hair.formats.outputs import atomic_open

    colours = {("ignore", "off"): "#d62728", ("yield", "stop"): "#1f77b4", ("yield", "scale"): "#17becf",
               ("ignore", "stop"): "#ff7f0e", ("ignore", "scale"): "#bcbd22"}
    fig, ax = plt.subplots(figsize=(7.5, 4.8), dpi=120)
    for config in dict.fromkeys((r["behaviour"], r["mode"]) for r in rows):
        mine = [r for r in rows if (r["behaviour"], r["mode"]) == config and r["scenario"] in SSM_SCENARIOS
                and r["least_moving_margin_m"] is not None]
        if not mine:
            continue
        ax.scatter([r["least_moving_margin_m"] for r in mine], [r["throughput_per_min"] for r in mine], s=16, alpha=0.7,
                   color=colours.get(config), label=f"{config[0]}, layer {config[1]}")
    ax.axvline(0.0, color="grey", lw=0.8, ls="--")
    ax.set_xlabel("least margin d - S_p while the arm moves (no protective stop), true poses [m]")
    ax.set_ylabel("goals reached per minute")
    ax.set_title("shared bench: throughput against the least protective margin (one point per run)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = Path(path)
    with atomic_open(path, "wb") as fh:
        fig.savefig(fh, format=path.suffix.lstrip(".") or "png")
    plt.close(fig)
    return path
