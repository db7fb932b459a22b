"""Make the figures of the README and docs/: the paper-style probability plots of paper_test1..3 (paper preset, then
hair preset), read back out of their recordings as `hair plot` does, and rendered views of the workcell
(overview and the worker's HMD view) during yield_random (the ghost arm and the goal hologram) and
stop_gesture (the arm stopped by the worker's stop gesture) and left_stop (by the left hand's), the
probability plots with the hand action band of stop_gesture and flinch and of two_hands and left_stop,
and the HMD's survey of the cell (referencing and goal detection). Stamps docs/figures.json
(:mod:`hair.regression.stamps`).

    python tools/make_figures.py [--out docs] [--runs runs]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from hair.record import RecordConfig
from hair.record.plot import plot_recordings
from hair.regression.stamps import write_stamps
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

    def decide(self, t, estimate, *actions, **options):  # grab the frames once the run reaches at_s
        events = original(self, t, estimate, *actions, **options)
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


def _survey_figure(out: Path) -> Path:
    """The survey: the depth camera's two frames, and from above the cloud with the arm model at the
    user's guess and where the registration put it, and the detected goal points."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hair.record.plot import save_figure
    from hair.sim.layout import load_layout
    from hair.sim.survey import SurveyConfig, survey
    from hair.sim.workcell import Workcell

    layout = load_layout("paper_arc")
    result = survey(Workcell(layout), SurveyConfig(guess_m=0.10, guess_deg=10.0), np.random.default_rng(0))
    fig = plt.figure(figsize=(17, 4.0))
    for k, (frame, title) in enumerate(zip(result.frames, ("depth camera: the worker looks at the arm",
                                                            "... then at the goals"))):
        ax = fig.add_subplot(1, 4, k + 1)
        ax.imshow(frame.rgb)
        ax.set_title(title, fontsize=9)
        ax.axis("off")
    ax = fig.add_subplot(1, 4, 3)
    ax.imshow(np.where(result.frames[0].depth > 0, result.frames[0].depth, np.nan), cmap="viridis")
    ax.set_title("its depth [m] (3 mm noise)", fontsize=9)
    ax.axis("off")
    ax = fig.add_subplot(1, 4, 4)
    cloud = result.cloud[::7]
    ax.scatter(cloud[:, 0], cloud[:, 1], s=0.2, c="0.75", label="HMD cloud")
    model = result.model[::15]
    for T, colour, label in ((result.guess, "tab:orange", "arm at the user's guess (10 cm, 10 deg off)"),
                             (result.T_world_base, "tab:green", "arm referenced")):
        pts = model @ T[:3, :3].T + T[:3, 3]
        ax.scatter(pts[:, 0], pts[:, 1], s=0.3, c=colour, label=label)
    for g in result.goals:
        ax.plot(*g.position[:2], "k+", ms=8)
    dt, dr = result.base_error
    ax.set_title(f"from above: referenced to {dt * 1000:.1f} mm / {np.degrees(dr):.2f} deg; goals (+) within "
                 f"{max(result.goal_errors(layout).values()) * 1000:.0f} mm", fontsize=9)
    ax.set_aspect("equal")
    ax.set_xlim(0.0, 1.3)
    ax.set_ylim(-0.7, 0.8)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=7, markerscale=15)
    fig.tight_layout()
    path = out / "survey.png"
    save_figure(fig, path)
    plt.close(fig)
    return path


def _plot_runs(args: argparse.Namespace, names: tuple[str, ...], figure: str, preset: str | None = None,
               titles: list[str] | None = None) -> Path:
    """Run the scenarios (recorded, images off; under ``runs/<name>[_<preset>]``) and plot them side by side."""
    recordings = []
    for name in names:
        out = args.runs / (name if preset is None else f"{name}_{preset}")
        run_scenario(load_scenario(name), preset=preset or "hair", out=out, record_config=RecordConfig(images_hz=0))
        recordings.append(out / "recording.rrd")
    return plot_recordings(recordings, args.out / figure, titles=titles or list(names))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="docs", type=Path)
    parser.add_argument("--runs", default="runs", type=Path)
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    print("wrote", _survey_figure(args.out))
    for preset, figure in (("paper", "paper_tests.png"), ("hair", "paper_tests_hair.png")):
        names = ("paper_test1", "paper_test2", "paper_test3")
        print("wrote", _plot_runs(args, names, figure, preset, [f"{n} ({preset} preset)" for n in names]))
    print("wrote", _plot_runs(args, ("stop_gesture", "flinch"), "hand_actions.png"))
    print("wrote", _plot_runs(args, ("two_hands", "left_stop"), "two_hands.png"))
    print("wrote", _render(args.out, "yield_random", 4.0,
                           "workcell at t = {t:.1f} s: ghost arm ahead of the real arm, goal hologram", "workcell.png"))
    print("wrote", _render(args.out, "stop_gesture", 2.6,
                           "stop_gesture at t = {t:.1f} s: the worker shows the stop gesture, the arm has stopped",
                           "stop_gesture.png"))
    print("wrote", _render(args.out, "left_stop", 3.9,
                           "left_stop at t = {t:.1f} s: the stop gesture with the left hand, the arm has stopped",
                           "left_stop.png"))
    print("wrote", _render(args.out, "point_goal", 4.3,
                           "point_goal at t = {t:.1f} s: the worker points at the sphere, the arm has gone there",
                           "point_goal.png"))
    print("wrote", write_stamps(args.out / "figures.json") and args.out / "figures.json",
          "(each figure's runs and the commit it was made on top of; tests/test_figures.py checks them)")


if __name__ == "__main__":
    main()
