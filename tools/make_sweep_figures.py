"""The paper's parameter study from its sweeps: run (or resume) scenarios/sweeps/paper_alpha.toml and
paper_beta.toml, then draw from their tables the paper's panels (the probabilities over test 1 for each
value, preset paper, seed 0) and each parameter against time in unknown, leading-goal switches and lock
fraction over the ten seeds for both presets; figures and the study tables to docs/.

    python tools/make_sweep_figures.py [--jobs 2]
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from hair.bench.quality import write_csv
from hair.scenario import scenario_dir
from hair.sweep import load_spec, run_sweep
from hair.sweep.figures import plot_panels, plot_study, study_table

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args()
    for name, param in (("paper_alpha", "alpha"), ("paper_beta", "beta")):
        out = ROOT / "runs" / "sweeps" / name
        rows = run_sweep(load_spec(scenario_dir() / "sweeps" / f"{name}.toml"), out, jobs=args.jobs, progress=True)
        plot_panels(rows, param, out, DOCS / f"sweep_{param}_panels.png", preset="paper")
        plot_study(rows, param, DOCS / f"sweep_{param}.png",
                   title=f"paper_test1: {param} against the paper's measures, mean and one sd over 10 seeds")
        write_csv(study_table(rows, param), DOCS / f"sweep_{param}.csv")
        print(f"wrote docs/sweep_{param}_panels.png, docs/sweep_{param}.png, docs/sweep_{param}.csv")
