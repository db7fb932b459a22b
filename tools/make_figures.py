"""Make the README's figures: the paper-style probability plots of paper_test1..3 (paper preset, then
hair preset), read back out of their recordings as `hair plot` does, and rendered views of the workcell
(overview and the worker's HMD view) during yield_random (the ghost arm and the goal hologram) and
stop_gesture (the arm stopped by the worker's stop gesture), and the probability plots with the hand
action band of stop_gesture and flinch.

    python tools/make_figures.py [--out docs] [--runs runs]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from hair.plot import plot_recordings
from hair.record import RecordConfig
from hair.runner import run_scenario
from hair.scenario import load_scenario


def _render(out: Path, scenario_name: str, at_s: float, overview_title: str, filename: str) -> Path:
    """Run a robot scenario up to ``at_s`` and render the overview and the HMD view side by side."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hair.sim.render import Camera

    scenario = load_scenario(scenario_name)

    class _Stop(Exception):
        pass

    frames: dict[str, np.ndarray] = {}
    from hair import runner

    original = runner.Coworker.decide

    def decide(self, t, estimate, action=None):  # grab the frames once the run reaches at_s
        events = original(self, t, estimate, action)
        if t >= at_s and not frames:
            frames["overview"] = Camera(self.cell, "overview", 960, 540).render()
            frames["hmd"] = Camera(self.cell, "human/hmd", 960, 540).render()
            raise _Stop
        return events

    runner.Coworker.decide = decide
    try:
        run_scenario(scenario, record=False)
    except _Stop:
        pass
    finally:
        runner.Coworker.decide = original
    fig, axes = plt.subplots(1, 2, figsize=(16, 4.8))
    for ax, (name, img) in zip(axes, frames.items()):
        ax.imshow(img)
        ax.set_title({"overview": overview_title.format(t=at_s), "hmd": "the worker's HMD view"}[name])
        ax.axis("off")
    fig.tight_layout()
    path = out / filename
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="docs", type=Path)
    parser.add_argument("--runs", default="runs", type=Path)
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    for preset, figure in (("paper", "paper_tests.png"), ("hair", "paper_tests_hair.png")):
        recordings = []
        for name in ("paper_test1", "paper_test2", "paper_test3"):
            out = args.runs / f"{name}_{preset}"
            run_scenario(load_scenario(name), preset=preset, out=out, record_config=RecordConfig(images_hz=0))
            recordings.append(out / "recording.rrd")
        titles = [f"{n} ({preset} preset)" for n in ("paper_test1", "paper_test2", "paper_test3")]
        print("wrote", plot_recordings(recordings, args.out / figure, titles=titles))
    robot_runs = []
    for name in ("stop_gesture", "flinch"):
        out = args.runs / name
        run_scenario(load_scenario(name), out=out, record_config=RecordConfig(images_hz=0))
        robot_runs.append(out / "recording.rrd")
    print("wrote", plot_recordings(robot_runs, args.out / "hand_actions.png", titles=["stop_gesture", "flinch"]))
    print("wrote", _render(args.out, "yield_random", 4.0,
                           "workcell at t = {t:.1f} s: ghost arm ahead of the real arm, goal hologram", "workcell.png"))
    print("wrote", _render(args.out, "stop_gesture", 2.6,
                           "stop_gesture at t = {t:.1f} s: the worker shows the stop gesture, the arm has stopped",
                           "stop_gesture.png"))
    print("wrote", _render(args.out, "point_goal", 4.3,
                           "point_goal at t = {t:.1f} s: the worker points at the sphere, the arm has gone there",
                           "point_goal.png"))


if __name__ == "__main__":
    main()
