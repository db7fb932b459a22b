"""The project's files: traces and goals (:mod:`~hair.formats.trace`), estimate tables
(:mod:`~hair.formats.estimates`), arm states (:mod:`~hair.formats.arm_states`), and the atomic writes
and output folders every writer shares (:mod:`~hair.formats.outputs`)."""

from hair.formats.arm_states import read_arm_states, write_arm_states
from hair.formats.estimates import write_estimates
from hair.formats.outputs import atomic_open, atomic_write_text, prepare_run_dir
from hair.formats.trace import (
    LabelledReach,
    iter_trace,
    read_goals,
    read_reaches,
    read_trace,
    write_goals,
    write_reaches,
    write_trace,
)

__all__ = ["LabelledReach", "atomic_open", "atomic_write_text", "iter_trace", "prepare_run_dir", "read_arm_states",
           "read_goals", "read_reaches", "read_trace", "write_arm_states", "write_estimates", "write_goals",
           "write_reaches", "write_trace"]
