"""Faults and hostile input (issue 19): each reproduced first, then answered by a clear error or the
right behaviour."""

import io
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import popen

from hair.errors import HairError, InvalidInputError, TraceFormatError
from hair.estimation import GoalEstimator
from hair.formats.trace import iter_trace, read_trace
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
    from hair.record.plot import plot_recordings

    with pytest.raises(InvalidInputError, match=r"titles: give one per recording \(2\), got 1"):
        plot_recordings([tmp_path / "a.rrd", tmp_path / "b.rrd"], tmp_path / "x.png", titles=["only"])


@pytest.mark.slow
def test_version():
    out = subprocess.run([sys.executable, "-m", "hair.cli", "--version"], capture_output=True, text=True, check=True)
    from hair import __version__

    assert out.stdout.strip() == f"hair {__version__}"


def test_trace_errors_are_the_projects_own():
    with pytest.raises(HairError):
        list(iter_trace(["t,hand_x\n"], "x"))
    assert issubclass(TraceFormatError, HairError)


SWEEP_GOALS = ROOT / "scenarios" / "traces" / "sweep_goals.json"


def _hair(*args, **kw):
    return subprocess.run([sys.executable, "-m", "hair.cli", *map(str, args)], capture_output=True, text=True,
                          check=False, **kw)


@pytest.mark.slow
@pytest.mark.parametrize("argv", [
    ["run", "tracking_loss", "--out", "{file}"],
    ["run", "tracking_loss", "--out", "/proc/x"],
    ["estimate", SWEEP, "--goals", SWEEP_GOALS, "-o", "{dir}"],
    ["estimate", SWEEP, "--goals", SWEEP_GOALS, "-o", "/proc/x/out.csv"],
    ["estimate", "-", "--goals", SWEEP_GOALS, "-o", "/proc/x/out.csv"],
    ["estimate", SWEEP, "--goals", SWEEP_GOALS, "--record", "/proc/x.rrd"],
    ["plot", "a.rrd", "-o", "/proc/x.png"],
    ["plot", "a.rrd", "-o", "x.txt"],
    ["label", SWEEP, "--goals", SWEEP_GOALS, "-o", "/proc/x.csv"],
    ["bench", "reach", "3", "-o", "/proc/x.png"],
])
def test_an_output_that_cannot_be_written_is_refused_before_any_work(tmp_path, argv):
    (tmp_path / "file").write_text("x")
    argv = [str(a).format(file=tmp_path / "file", dir=tmp_path) for a in argv]
    out = _hair(*argv, input="", timeout=60)
    assert out.returncode == 2, out.stderr
    assert out.stderr.startswith("hair: error: ") and "Traceback" not in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1
    assert out.stdout == ""  # nothing ran


def test_a_run_folder_holding_another_run_is_refused_unless_force(tmp_path):
    from hair.cli import main

    folder = tmp_path / "run"
    folder.mkdir()
    (folder / "trace.csv").write_text("old")
    (folder / "cue.wav").write_text("old")
    (folder / "notes.txt").write_text("mine")
    assert main(["run", "tracking_loss", "--out", str(folder), "--quiet", "--no-record"]) == 2
    assert (folder / "trace.csv").read_text() == "old"
    assert main(["run", "tracking_loss", "--out", str(folder), "--quiet", "--no-record", "--force"]) == 0
    assert not (folder / "cue.wav").exists()  # the old run's files are gone, the user's own stay
    assert (folder / "notes.txt").read_text() == "mine"
    assert (folder / "trace.csv").read_text().startswith("t,")


def test_atomic_write_leaves_the_old_file_when_interrupted(tmp_path):
    from hair.formats.outputs import atomic_open

    target = tmp_path / "a.csv"
    target.write_text("old\n")
    with pytest.raises(KeyboardInterrupt), atomic_open(target) as fh:
        fh.write("half of a new")
        raise KeyboardInterrupt
    assert target.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["a.csv"]


@pytest.mark.slow
@pytest.mark.parametrize("sig, after", [("SIGINT", 0.0), ("SIGTERM", 0.0), ("SIGTERM", 2.0)])
def test_an_interrupted_run_writes_its_summary_marked_interrupted(tmp_path, sig, after):
    """Signalled as soon as the run says it is running (while it builds the workcell), or later."""
    import json
    import signal
    import time

    out = tmp_path / "run"
    proc = popen([sys.executable, "-m", "hair.cli", "run", "paper_test3", "--out", str(out), "--quiet",
                             "--no-record", "--pace", "1"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout.readline().startswith("running paper_test3")
    time.sleep(after)
    proc.send_signal(getattr(signal, sig))
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert (out / "summary.json").exists(), f"no summary; the run's stderr:\n{err}\nits folder: {sorted(out.iterdir()) if out.exists() else 'none'}"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted"


@pytest.mark.parametrize("goals, match", [
    ([], "holds no goal"),
    ([{"id": "a", "position": [0.5, 0, 0.8]}, {"id": "b", "position": [0.5, 0.0002, 0.8]}], "0.20 mm apart"),
    ([{"id": "a", "position": [0.5, 0, 0.8]}, {"id": "a", "position": [0.5, 0.2, 0.8]}], "two goals are called 'a'"),
])
def test_goals_files_that_no_estimate_can_use_are_refused(tmp_path, goals, match):
    import json

    from hair.formats.trace import read_goals

    path = tmp_path / "goals.json"
    path.write_text(json.dumps({"goals": goals}))
    with pytest.raises(TraceFormatError, match=match):
        read_goals(path)


def test_a_header_only_trace_is_refused(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text(SWEEP.read_text().splitlines()[0] + "\n")
    with pytest.raises(TraceFormatError, match="holds a header but no sample"):
        read_trace(path)


def test_reaches_outside_the_trace_are_an_error_or_a_warning(tmp_path, capsys):
    from hair.cli import main

    whole = read_trace(SWEEP)
    (tmp_path / "other_clock.csv").write_text("t_start,t_end,goal\n1000,1001,cube\n2000,2001,cube\n")
    assert main(["estimate", str(SWEEP), "--goals", str(SWEEP_GOALS), "--reaches", str(tmp_path / "other_clock.csv")]) == 2
    assert "another clock?" in capsys.readouterr().err
    (tmp_path / "some.csv").write_text(f"t_start,t_end,goal\n{whole[5].t},{whole[20].t},cube\n1000,1001,cube\n")
    assert main(["estimate", str(SWEEP), "--goals", str(SWEEP_GOALS), "--reaches", str(tmp_path / "some.csv")]) == 0
    err = capsys.readouterr().err
    assert "reach 1000-1001 s (cube) has no sample" in err and err.count("warning") == 1


def _live_stream(rrd):
    """``hair estimate - --record rrd`` fed the header and 100 samples of the sweep, which then stalls;
    returns once the 100 estimate rows came back (as the samples arrived)."""
    proc = popen([sys.executable, "-m", "hair.cli", "estimate", "-", "--goals", str(SWEEP_GOALS),
                             "--record", str(rrd)], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    proc.stdin.write("".join(SWEEP.read_text().splitlines(keepends=True)[:101]))
    proc.stdin.flush()
    for _ in range(101):
        proc.stdout.readline()
    return proc


@pytest.mark.slow
def test_a_live_stream_is_recorded_even_when_it_is_interrupted(tmp_path):
    import signal
    import time

    from hair.record.plot import read_probabilities

    rrd = tmp_path / "live.rrd"
    proc = _live_stream(rrd)
    time.sleep(0.2)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "recorded 100 samples" in err
    probs = read_probabilities(rrd)
    assert len(probs["cube"].values) == 100


def test_a_truncated_recording_is_read_as_far_as_it_goes(tmp_path):
    import warnings

    from hair.record import record_trace
    from hair.record.plot import TruncatedRecordingWarning, read_probabilities

    goals = [Goal("a", (0.5, 0.2, 0.8)), Goal("b", (0.5, -0.2, 0.8))]
    obs = read_trace(SWEEP)
    est = GoalEstimator(goals, preset="hair").run(obs)
    whole = tmp_path / "whole.rrd"
    record_trace(whole, goals, obs, est)
    data = whole.read_bytes()
    cut = tmp_path / "cut.rrd"
    cut.write_bytes(data[: int(len(data) * 0.98)])
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        probs = read_probabilities(cut)
    assert any(issubclass(w.category, TruncatedRecordingWarning) for w in seen)
    assert len(probs["a"].values) == len(obs)  # the probabilities came before the cut
    cut.write_bytes(b"not a recording at all")
    from hair.record.plot import RecordingReadError

    with pytest.raises(RecordingReadError, match="cannot read recording"):
        read_probabilities(cut)



@pytest.mark.slow
def test_a_killed_live_stream_keeps_its_recording_up_to_the_last_batch(tmp_path):
    import signal
    import time
    import warnings

    from hair.record.plot import read_probabilities

    rrd = tmp_path / "live.rrd"
    proc = _live_stream(rrd)
    time.sleep(0.5)
    proc.send_signal(signal.SIGKILL)  # no handler runs: only what was written as it arrived is there
    proc.wait(timeout=30)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        probs = read_probabilities(rrd)
    assert len(probs["cube"].values) == 90  # three batches of 30 samples


@pytest.mark.parametrize("argv", [["run", "nope"], ["sweep", "--scenario", "nope"],
                                  ["bench", "quality", "--estimators", "nope"], ["bench", "safety", "--scenarios", "nope"]])
def test_every_command_that_writes_a_folder_takes_o_as_well_as_out(tmp_path, capsys, argv):
    from hair.cli import main

    assert main([*argv, "-o", str(tmp_path / "out")]) == 2  # the bad name, not the flag, is what is refused
    err = capsys.readouterr().err
    assert "unrecognized arguments" not in err and "nope" in err
