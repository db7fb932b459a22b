"""Parameter studies at scale: scenarios x a grid of parameters x seeds, each a headless run in its own
folder, on a process pool or Ray, resumable, into one results table (docs/sweeps.md)."""

from hair.sweep.execute import BACKENDS, flatten, run_one, run_sweep, write_table
from hair.sweep.spec import RUN_KEYS, RunSpec, SweepSpec, load_spec, parse_grid

__all__ = ["BACKENDS", "RUN_KEYS", "RunSpec", "SweepSpec", "flatten", "load_spec", "parse_grid", "run_one",
           "run_sweep", "write_table"]
