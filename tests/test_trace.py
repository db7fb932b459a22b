import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import popen

from hair.cli import main
from hair.errors import TraceFormatError
from hair.estimation import GoalEstimator
from hair.formats.trace import TRACE_COLUMNS, iter_trace, read_goals, read_trace, write_goals, write_trace
from hair.types import Goal, Observation

HEADER = ",".join(TRACE_COLUMNS)
TRACES = Path(__file__).resolve().parents[1] / "scenarios" / "traces"
SWEEP, SWEEP_GOALS = str(TRACES / "sweep.csv"), str(TRACES / "sweep_goals.json")



def test_trace_round_trip_keeps_lost_hands_and_missing_gaze(tmp_path):
    obs = [
        Observation(0.0, [0.1, 0.2, 0.3], [0, 0, 1.5], [1, 0, 0]),
        Observation(0.1, None, [0, 0, 1.5], [0, 1, 0]),
        Observation(0.2, [0.1, 0.2, 0.4]),
    ]
    path = tmp_path / "t.csv"
    write_trace(path, obs)
    back = read_trace(path)
    assert [o.t for o in back] == [0.0, 0.1, 0.2]
    assert back[1].hand is None and back[2].head is None and back[2].gaze is None
    np.testing.assert_allclose(back[0].hand, [0.1, 0.2, 0.3])


@pytest.mark.parametrize(
    "row, fragment",
    [
        ("0.1,0,0,1.5,1,0,0,0.1,,0.3", "hand cells must be all empty or all numbers"),
        ("0.1,0,0,1.5,1,0,0,0.1,abc,0.3", "hand cells must be numbers"),
        ("0.1,0,0,1.5,0,0,0,0.1,0.2,0.3", "gaze must be a non-zero direction"),
        ("0.1,0,0,1.5,1,0,0", "expected 10 cells, got 7"),
        ("x,0,0,1.5,1,0,0,0.1,0.2,0.3", "t must be a number"),
        ("0.1,0,0,1.5,1,0,0,0.1,nan,0.3", "hand must be finite"),
        ("0.1,0,0,1.5,,,,0.1,0.2,0.3", "given together"),
    ],
)
def test_malformed_row_is_reported_with_its_line_number(tmp_path, row, fragment):
    path = tmp_path / "bad.csv"
    path.write_text(f"# comment\n{HEADER}\n0.0,0,0,1.5,1,0,0,0.1,0.2,0.3\n{row}\n")
    with pytest.raises(TraceFormatError, match=f"bad.csv:4: .*{fragment}"):
        read_trace(path)


def test_missing_columns_and_time_going_backwards_are_errors(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("t,hand_x\n0,1\n")
    with pytest.raises(TraceFormatError, match=r"header lacks columns \['head_x'"):
        read_trace(path)
    path.write_text(f"{HEADER}\n1.0,,,,,,,0,0,0\n0.5,,,,,,,0,0,0\n")
    with pytest.raises(TraceFormatError, match="bad.csv:3: t must be finite and non-decreasing"):
        read_trace(path)


def test_goals_from_json_and_toml(tmp_path):
    goals = [Goal("cube", [0.5, 0, 0.85]), Goal("sphere", [0.4, -0.3, 0.85])]
    write_goals(tmp_path / "g.json", goals)
    assert [g.id for g in read_goals(tmp_path / "g.json")] == ["cube", "sphere"]
    (tmp_path / "g.toml").write_text('[[goals]]\nid = "cube"\nposition = [0.5, 0.0, 0.85]\n')
    np.testing.assert_allclose(read_goals(tmp_path / "g.toml")[0].position, [0.5, 0, 0.85])


@pytest.mark.parametrize(
    "name, text, fragment",
    [
        ("g.json", "{not json", "not valid json"),
        ("g.json", json.dumps({"goals": [{"id": "a"}]}), "entry 0 must have 'id' and 'position'"),
        ("g.json", json.dumps({"goals": [{"id": "a", "position": [0, 0]}]}), r"entry 0: Goal\('a'\).position must have shape"),
        ("g.yaml", "goals: []", "must end in .json or .toml"),
    ],
)
def test_broken_goals_files_are_clear_errors(tmp_path, name, text, fragment):
    (tmp_path / name).write_text(text)
    with pytest.raises(TraceFormatError, match=fragment):
        read_goals(tmp_path / name)


def test_cli_estimate_replays_the_bundled_trace(tmp_path, capsys):
    out = tmp_path / "est.csv"
    code = main(["estimate", SWEEP, "--goals", SWEEP_GOALS, "-o", str(out)])
    assert code == 0
    printed = capsys.readouterr().out
    for state in ("cylinder", "cube", "sphere", "unknown"):
        assert state in printed
    lines = out.read_text().splitlines()
    assert lines[0] == "t,updated,state,phi,p_cylinder,p_cube,p_sphere,p_unknown,p_irrational"
    assert len(lines) == 1 + len(read_trace(SWEEP))
    probs = np.array([[float(x) for x in line.split(",")[4:]] for line in lines[1:]])
    np.testing.assert_allclose(probs.sum(axis=1), 1.0, atol=1e-5)


def test_cli_reports_bad_parameters_without_a_traceback(capsys):
    code = main(["estimate", SWEEP, "--goals", SWEEP_GOALS, "--param", "alpha=2"])
    assert code == 2
    assert "alpha must be a probability in [0, 1], got 2.0" in capsys.readouterr().err
    code = main(["estimate", SWEEP, "--goals", SWEEP_GOALS, "--param", "alpha"])
    assert code == 2
    assert "--param must look like key=value, got 'alpha'" in capsys.readouterr().err


def test_cli_parameters_are_typed_by_the_preset(capsys):
    from hair.estimation import resolve_params

    assert resolve_params("hair", gaze_updates="no", m="5", commit="none").gaze_updates is False
    assert main(["estimate", SWEEP, "--goals", SWEEP_GOALS, "--param", "gaze_updates=maybe"]) == 2
    assert "parameter gaze_updates must be true or false, got 'maybe'" in capsys.readouterr().err


def _live(args):
    return popen([sys.executable, "-m", "hair.cli", "estimate", "-", "--goals", SWEEP_GOALS, *args],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, bufsize=1)


@pytest.mark.slow
def test_live_estimate_answers_each_row_as_it_arrives_and_equals_the_replay(tmp_path):
    """`hair estimate -` reads rows from a live stream: the estimate of a row comes out before the next
    row is sent, and the whole stream gives the replay's estimates."""
    lines = Path(SWEEP).read_text().splitlines()
    proc = _live([])
    proc.stdin.write(lines[0] + "\n")
    header = proc.stdout.readline().strip().split(",")
    assert header[:4] == ["t", "updated", "state", "phi"]
    rows = []
    for line in lines[1:]:
        proc.stdin.write(line + "\n")
        rows.append(proc.stdout.readline().strip().split(","))  # blocks until this row's estimate is out
    proc.stdin.close()
    assert proc.wait(timeout=30) == 0
    assert "samples" in proc.stderr.read()
    replay = GoalEstimator(read_goals(SWEEP_GOALS)).run(read_trace(SWEEP))
    assert len(rows) == len(replay)
    assert [r[2] for r in rows] == [e.state for e in replay]
    np.testing.assert_allclose(np.array([r[4:] for r in rows], float), [e.probs for e in replay], atol=1e-6)


@pytest.mark.slow
def test_live_estimate_stops_at_a_malformed_row_keeping_what_was_written(tmp_path):
    lines = Path(SWEEP).read_text().splitlines()
    out = tmp_path / "live.csv"
    proc = _live(["-o", str(out)])
    _, err = proc.communicate("\n".join(lines[:11] + ["0.5,0,0,1.5,1,0,0,0.2,oops,0.9"] + lines[11:20]) + "\n", timeout=30)
    assert proc.returncode == 2
    assert "<stdin>:12: hand cells must be numbers" in err
    assert len(out.read_text().splitlines()) == 1 + 10  # the header and the ten rows before the bad one


@pytest.mark.slow
def test_skip_bad_rows_reports_each_and_goes_on_past_it(tmp_path, capsys):
    lines = Path(SWEEP).read_text().splitlines()
    # Row 12 garbled, row 15 going back in time: both skipped, the rest estimated as the clean trace.
    bad = lines[:11] + ["0.5,0,0,1.5,1,0,0,0.2,oops,0.9"] + lines[11:13] + ["0.0," + lines[13].split(",", 1)[1]] + lines[13:40]
    skipped = []
    obs = list(iter_trace(bad, "<test>", skipped.append))
    assert [str(e).split(":")[1] for e in skipped] == ["12", "15"]
    assert "hand cells must be numbers" in str(skipped[0]) and "non-decreasing" in str(skipped[1])
    clean = read_trace(SWEEP)[:39]
    assert [o.t for o in obs] == [o.t for o in clean]
    path = tmp_path / "bad.csv"
    path.write_text("\n".join(bad) + "\n")
    out = tmp_path / "est.csv"
    assert main(["estimate", str(path), "--goals", SWEEP_GOALS, "-o", str(out), "--skip-bad-rows"]) == 0
    err = capsys.readouterr().err
    assert "skipped" in err and "bad.csv:12: hand cells must be numbers" in err and "bad.csv:15:" in err
    assert len(out.read_text().splitlines()) == 1 + 39
    # Without the flag the first bad row stops the run, naming it.
    assert main(["estimate", str(path), "--goals", SWEEP_GOALS, "-o", str(out)]) == 2
    assert "bad.csv:12: hand cells must be numbers" in capsys.readouterr().err
    # Live, the same: the stream goes on past the bad row.
    proc = _live(["-o", str(out), "--skip-bad-rows"])
    _, err = proc.communicate("\n".join(bad) + "\n", timeout=30)
    assert proc.returncode == 0 and "<stdin>:12: hand cells must be numbers" in err
    assert len(out.read_text().splitlines()) == 1 + 39


@pytest.mark.slow
def test_traces_carry_the_hand_joints_and_replay_the_runs_hand_actions(tmp_path, capsys):
    """A run's trace.csv holds the 21 keypoints; `hair estimate` on it names the same hand actions the
    run did, live from stdin too."""
    from hair.runner import run_scenario
    from hair.scenario import load_scenario
    from hair.sim.layout import load_layout

    result = run_scenario(load_scenario("stop_gesture"), out=tmp_path / "run", record=False)
    trace = tmp_path / "run" / "trace.csv"
    goals = tmp_path / "goals.json"
    write_goals(goals, load_layout("paper_arc").goals)
    observations = read_trace(trace)
    seen = [o for o in observations if o.keypoints is not None]
    assert len(seen) == len(observations)  # no dropouts in this scenario
    run_kp = [o.keypoints for o in result.observations]
    np.testing.assert_allclose(np.array([o.keypoints for o in observations]), np.array(run_kp), atol=1e-5)
    out = tmp_path / "replay.csv"
    assert main(["estimate", str(trace), "--goals", str(goals), "-o", str(out)]) == 0
    assert "hand actions:" in capsys.readouterr().out
    replayed = [line.split(",")[-1] for line in out.read_text().splitlines()[1:]]
    assert replayed == [a.label for a in result.actions["right"]]
    assert "stop" in replayed
    proc = subprocess.run([sys.executable, "-m", "hair.cli", "estimate", "-", "--goals", str(goals)],
                          check=False, input=trace.read_text(), capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    live = [line.split(",")[-1] for line in proc.stdout.splitlines()[1:]]
    assert live == replayed


def test_keypoint_columns_are_all_or_none_and_their_bad_cells_are_named(tmp_path):
    from hair.formats.trace import KEYPOINT_COLUMNS

    header = ",".join(TRACE_COLUMNS + KEYPOINT_COLUMNS[:-3])
    path = tmp_path / "partial.csv"
    path.write_text(header + "\n")
    with pytest.raises(TraceFormatError, match="keypoint columns must be all 63 or none; lacks"):
        read_trace(path)
    cells = ["0.5", "0", "0", "1.5", "1", "0", "0", "0.2", "0", "0.9"] + ["0.1"] * 63
    cells[10 + 7] = "x"  # kp2_y
    path.write_text(",".join(TRACE_COLUMNS + KEYPOINT_COLUMNS) + "\n" + ",".join(cells) + "\n")
    with pytest.raises(TraceFormatError, match=r":2: keypoints cells must be numbers, got \{'kp2_y': 'x'\}"):
        read_trace(path)


def test_observation_keypoints_are_checked():
    with pytest.raises(ValueError, match=r"Observation.keypoints must have shape \(21, 3\), got \(21, 2\)"):
        Observation(0.0, [0, 0, 0], keypoints=np.zeros((21, 2)))
    bad = np.zeros((21, 3))
    bad[4, 1] = np.inf
    with pytest.raises(ValueError, match=r"keypoints \[4\] are not"):
        Observation(0.0, [0, 0, 0], keypoints=bad)
    assert not Observation(0.0, [0, 0, 0], keypoints=np.zeros((21, 3))).keypoints.flags.writeable
