"""Faults and hostile input (issue 19): each reproduced first, then answered by a clear error or the
right behaviour."""

import io
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hair.errors import HairError, InvalidInputError, TraceFormatError
from hair.estimation import GoalEstimator
from hair.trace import iter_trace, read_trace
from hair.types import Goal, Observation

ROOT = Path(__file__).resolve().parents[1]
SWEEP = ROOT / "scenarios" / "traces" / "sweep.csv"


def test_a_garbled_timestamp_under_skip_bad_rows_skips_that_row_only():
    lines = SWEEP.read_text().splitlines(keepends=True)
    cells = lines[101].split(",")
    cells[0] = "1000.0"
    garbled = lines[:101] + [",".join(cells)] + lines[102:]
    errors = []
    got = list(iter_trace(garbled, "sweep", on_bad_row=errors.append))
    whole = read_trace(SWEEP)
    assert len(got) == len(whole) - 1  # only the garbled row is lost
    assert got[-1].t == whole[-1].t
    assert len(errors) == 1 and "jumps" in str(errors[0]) and "sweep:102" in str(errors[0])


def test_a_real_pause_in_the_stream_is_kept():
    lines = SWEEP.read_text().splitlines(keepends=True)
    later = [lines[0]] + lines[1:50] + [",".join([str(float(l.split(",")[0]) + 60.0), *l.split(",")[1:]])
                                          for l in lines[50:]]
    errors = []
    got = list(iter_trace(later, "sweep", on_bad_row=errors.append))
    assert len(got) == len(lines) - 1 and not errors


def test_a_byte_order_mark_on_a_stream_is_read_like_one_in_a_file():
    text = "\ufeff" + SWEEP.read_text()
    got = list(iter_trace(io.StringIO(text), "<stdin>"))
    assert len(got) == len(read_trace(SWEEP))


@pytest.mark.parametrize("value", [1e300, -1e155, 1001.0])
def test_an_absurd_coordinate_is_refused_not_folded_into_the_estimate(value):
    with pytest.raises(InvalidInputError, match=r"Observation.hand must lie within 1000 m"):
        Observation(0.0, (value, 0.0, 0.0))
    with pytest.raises(InvalidInputError, match="within 1000 m"):
        Goal("a", (0.0, value, 0.0))
    lines = SWEEP.read_text().splitlines(keepends=True)
    cols = lines[0].strip().split(",")
    cells = lines[30].split(",")
    cells[cols.index("hand_x")] = repr(value)
    errors = []
    got = list(iter_trace(lines[:30] + [",".join(cells)] + lines[31:], "sweep", on_bad_row=errors.append))
    assert len(errors) == 1 and "within 1000 m" in str(errors[0])
    goals = [Goal("a", (0.5, 0.2, 0.8)), Goal("b", (0.5, -0.2, 0.8))]
    estimates = GoalEstimator(goals, preset="hair").run(got)
    assert all(np.isfinite(e.probs).all() for e in estimates)


def test_fewer_plot_titles_than_recordings_is_a_clear_error(tmp_path):
    from hair.plot import plot_recordings

    with pytest.raises(InvalidInputError, match=r"titles: give one per recording \(2\), got 1"):
        plot_recordings([tmp_path / "a.rrd", tmp_path / "b.rrd"], tmp_path / "x.png", titles=["only"])


def test_version():
    out = subprocess.run([sys.executable, "-m", "hair.cli", "--version"], capture_output=True, text=True, check=True)
    from hair import __version__

    assert out.stdout.strip() == f"hair {__version__}"


def test_trace_errors_are_the_projects_own():
    with pytest.raises(HairError):
        list(iter_trace(["t,hand_x\n"], "x"))
    assert issubclass(TraceFormatError, HairError)
