"""Golden runs (hair run --check / --update): a run passes against itself, and a change shows as lines a
person can read, with what differed in how the two were made."""

import json
from pathlib import Path

import pytest

from hair.cli import main
from hair.regression.golden import Tolerances, compare


@pytest.fixture(scope="module")
def golden(tmp_path_factory):
    folder = tmp_path_factory.mktemp("golden")
    path = folder / "paper_test1.json"
    assert main(["run", "paper_test1", "--no-record", "--quiet", "--out", str(folder / "run"), "--check", str(path),
                 "--update"]) == 0
    return folder, path


def test_a_run_passes_against_its_own_golden_run(golden, capsys):
    folder, path = golden
    data = json.loads(path.read_text())
    assert data["scenario"] == "paper_test1" and data["preset"] == "hair" and data["hair"]
    assert [s for _, s in data["segments"]] == ["unknown", "cylinder", "cube", "sphere"]
    assert main(["run", "paper_test1", "--no-record", "--quiet", "--out", str(folder / "again"), "--check", str(path)]) == 0
    assert "as the golden run, within tolerances" in capsys.readouterr().out


@pytest.mark.slow
def test_a_changed_run_fails_with_readable_differences(golden, capsys):
    folder, path = golden
    assert main(["run", "paper_test1", "--no-record", "--quiet", "--preset", "paper", "--out", str(folder / "paper"),
                 "--check", str(path)]) == 1
    out = capsys.readouterr().out
    assert "preset: golden 'hair', this run 'paper'" in out
    assert "state sequence (segments of 0.2 s or more) changed: " in out
    assert "; unknown > cylinder > cube > sphere  ->" in out
    assert "reach 2 (cube): lock fraction 0.00 -> " in out
    assert (folder / "paper" / "diff.png").stat().st_size > 10_000  # the figure of what moved, beside the run


def test_segment_shifts_and_wrong_commits_are_named_with_their_tolerance():
    base = {"format": 1, "scenario": "s", "segments": [[0.0, "unknown"], [1.0, "cube"]], "labels": ["cube", "unknown",
            "irrational"], "t": [0.0, 1.0], "probs": [[0.0, 1.0, 0.0], [0.9, 0.1, 0.0]],
            "reaches": [{"goal": "cube", "final_estimate": "cube", "lock_fraction": 0.2, "wrong_commit": False}]}
    moved = {**base, "segments": [[0.0, "unknown"], [1.18, "cube"]],
             "reaches": [{"goal": "cube", "final_estimate": "cube", "lock_fraction": 0.2, "wrong_commit": True}]}
    diffs, notes = compare(base, moved, Tolerances())
    assert diffs == ["cube segment 2 starts 0.18 s later (1.18 s; tol. 0.05 s)", "reach 1 (cube): wrong commit no -> yes"]
    assert compare(base, base)[0] == [] and notes == []


def test_bad_golden_files_and_flags_are_refused_naming_them(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert main(["run", "paper_test1", "--no-record", "--out", str(tmp_path / "a"), "--check", str(bad)]) == 2
    assert f"--check {bad}: not a golden run" in capsys.readouterr().err
    assert main(["run", "paper_test1", "--no-record", "--out", str(tmp_path / "b"), "--check", str(tmp_path / "none.json")]) == 2
    assert "cannot read it" in capsys.readouterr().err and not (tmp_path / "b" / "summary.json").exists()
    assert main(["run", "paper_test1", "--no-record", "--out", str(tmp_path / "c"), "--update"]) == 2
    assert "--update needs --check" in capsys.readouterr().err


SEGMENTS = [[0.0, "unknown"], [0.5, "cylinder"], [2.6, "cube"], [4.7, "sphere"]]


@pytest.mark.parametrize("new, first", [
    ([[0.0, "unknown"], [0.5, "cylinder"], [2.9, "cube"], [4.7, "sphere"]], "cube segment 3 starts 0.30 s later"),
    ([[0.0, "unknown"], [0.5, "cylinder"], [4.7, "sphere"]], "cube segment 3 (at 2.60 s) is gone"),
    ([[0.0, "unknown"], [0.5, "cylinder"], [2.6, "sphere"], [4.7, "cube"]],
     "segment 3 is sphere > cube at 2.60 s instead of cube > sphere at 2.60 s"),
    ([[0.0, "unknown"], [0.5, "cylinder"], [1.5, "irrational"], [1.9, "cylinder"], [2.6, "cube"], [4.7, "sphere"]],
     "a new irrational > cylinder at 1.50 s (segment 3)"),
    ([[0.0, "unknown"], [0.3, "cylinder"], [2.6, "cube"], [4.7, "sphere"]], "cylinder segment 2 starts 0.20 s earlier"),
])
def test_the_diff_names_the_first_moved_segment(new, first):
    base = {"segments": SEGMENTS, "labels": [], "t": [], "probs": [], "reaches": []}
    diffs, _ = compare(base, {**base, "segments": new})
    assert first in diffs[0]


@pytest.mark.slow
def test_plot_diff_overlays_a_golden_file_and_a_run_folder(golden, tmp_path, capsys):
    folder, path = golden
    out = tmp_path / "d.png"
    assert main(["plot", "--diff", str(path), str(folder / "run"), "-o", str(out)]) == 0
    assert out.stat().st_size > 10_000
    from hair.regression.golden_plot import moved_segments, timeline_of

    now = timeline_of(folder / "run")
    assert [s for _, s in now["segments"]] == [s for _, s in timeline_of(path)["segments"]]
    shifted = {**now, "segments": [[t + (0.3 if k == 2 else 0.0), s] for k, (t, s) in enumerate(now["segments"])]}
    assert moved_segments(now, shifted) == [(now["segments"][2][0], now["segments"][2][0] + 0.3, "cube")]
    assert main(["plot", "--diff", str(path), "-o", str(out)]) == 2
    assert "--diff takes GOLDEN RUN" in capsys.readouterr().err


def test_a_golden_file_names_its_scenario_file_from_its_own_folder_and_runs_from_anywhere(tmp_path, monkeypatch):
    """The source is stored relative to the golden file (moved together, the pair still works), and one
    written the old way, relative to the folder it was made in, is found from the folders above it."""
    from hair.regression.golden import resolve_source, source_for

    (tmp_path / "scenarios").mkdir()
    (tmp_path / "golden").mkdir()
    scenario = tmp_path / "scenarios" / "my_cell.py"
    scenario.write_text("# a scenario file\n")
    monkeypatch.chdir(tmp_path)
    stored = source_for("scenarios/my_cell.py", "golden/my_cell.golden.json")
    assert stored == "../scenarios/my_cell.py" and source_for("paper_test1", "golden/x.golden.json") == "paper_test1"
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    golden = tmp_path / "golden" / "my_cell.golden.json"
    assert Path(resolve_source(stored, golden)).resolve() == scenario.resolve()
    assert Path(resolve_source("scenarios/my_cell.py", golden)).resolve() == scenario.resolve()  # the old form
    assert resolve_source("paper_test1", golden) == "paper_test1"


def test_the_diff_names_every_probability_that_moved_each_with_its_own_share():
    from hair.regression.golden import compare

    t = [k / 10 for k in range(10)]
    old = [[0.5, 0.3, 0.2]] * 10
    new = [[0.9, 0.3, 0.2]] * 4 + [[0.5, 0.3, 0.2]] * 4 + [[0.5, 0.0, 0.5]] * 2  # P(a) on 40%, P(b), P(c) on 20%
    base = {"format": 1, "scenario": "s", "segments": [], "reaches": [], "labels": ["a", "b", "c"], "t": t}
    diffs, _ = compare({**base, "probs": old}, {**base, "probs": new})
    moved = [d for d in diffs if d.startswith("P(")]
    assert [d.split(")")[0] for d in moved] == ["P(a", "P(b", "P(c"]
    assert "4 of 10 samples" in moved[0] and "2 of 10 samples" in moved[1] and "2 of 10 samples" in moved[2]
