"""The closed loop and its summary: deterministic for a seed, complete, and clear about bad input."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from hair.cli import long_segments, main
from hair.errors import UnknownNameError
from hair.formats.trace import read_trace
from hair.runner import run_scenario
from hair.scenario import load_scenario, scenario_names


@pytest.mark.slow
def test_two_runs_with_the_same_seed_give_identical_estimates():
    sc = load_scenario("noisy_paper_test1")
    a, b = run_scenario(sc, seed=3), run_scenario(sc, seed=3)
    assert [e.state for e in a.estimates] == [e.state for e in b.estimates]
    np.testing.assert_array_equal([e.probs for e in a.estimates], [e.probs for e in b.estimates])
    c = run_scenario(sc, seed=4)
    assert not np.array_equal([e.probs for e in a.estimates], [e.probs for e in c.estimates])


@pytest.mark.slow
def test_summary_holds_what_a_run_needs(tmp_path):
    result = run_scenario(load_scenario("paper_test1"), out=tmp_path)
    s = json.loads((tmp_path / "summary.json").read_text())
    for key in ("estimator", "sensors", "sim_time_s", "wall_time_s", "time_in_state_s", "states",
                "ground_truth", "reaches", "metrics", "timing_s", "physics_dt_s", "seed"):
        assert key in s
    assert s["sim_time_s"] == pytest.approx(result.estimates[-1].t, abs=0.02)
    assert s["physics_dt_s"] == 0.001 and s["sensors"]["rate_hz"] == 60.0
    assert sum(s["time_in_state_s"].values()) == pytest.approx(s["states"][-1][1])
    assert [r["goal"] for r in s["reaches"]] == ["cylinder", "cube", "sphere"]
    assert set(s["timing_s"]) == {"physics", "sensors", "estimator", "robot", "recording", "script", "other"}
    # The trace the HMD saw replays offline to the same estimates.
    from hair.estimation import GoalEstimator
    from hair.sim.layout import load_layout

    replay = GoalEstimator(load_layout("paper_arc").goals).run(read_trace(tmp_path / "trace.csv"))
    assert [e.state for e in replay] == [e.state for e in result.estimates]


def test_physics_runs_at_1khz_and_the_hmd_at_60hz():
    result = run_scenario(load_scenario("tracking_loss"))
    t = np.array([e.t for e in result.estimates])
    np.testing.assert_allclose(np.diff(t), 1 / 60, atol=0.0011)  # HMD ticks land on 1 ms physics steps


def test_unknown_scenario_lists_the_scenarios():
    with pytest.raises(UnknownNameError, match=r"scenarios: \[.*'paper_test1'"):
        load_scenario("paper_test9")
    assert {"paper_test1", "paper_test2", "paper_test3", "tracking_loss", "table_six"} <= set(scenario_names())


@pytest.mark.slow
def test_cli_run_writes_the_summary_and_list_names_every_scenario(tmp_path, capsys):
    assert main(["run", "tracking_loss", "--out", str(tmp_path / "r"), "--quiet"]) == 0
    assert (tmp_path / "r" / "summary.json").is_file()
    printed = capsys.readouterr().out
    assert "final accuracy 1.00" in printed
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    for t0, t1, state in summary["states"]:
        assert (f"{t0:7.3f} - {t1:7.3f} s  {state}" in printed) == (round(t1 - t0, 3) >= 0.1), (t0, t1, state)
    # A segment of exactly --min-segment (0.1 s) is printed, though 4.717 - 4.617 < 0.1 in floating point.
    rows = [[2.467, 2.567, "unknown"], [4.617, 4.717, "unknown"], [4.717, 4.8, "sphere"]]
    assert long_segments(rows, 0.1) == rows[:2]
    assert main(["list"]) == 0
    listed = capsys.readouterr().out
    assert all(name in listed for name in scenario_names())
    # One whole sentence per scenario: the docstring's first line.
    assert all(line.rstrip().endswith(".") for line in listed.splitlines() if line.strip()), listed


def test_cli_run_rejects_unknown_parameters_before_running(tmp_path, capsys):
    assert main(["run", "paper_test1", "--param", "gama=0.1", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "unknown estimator parameter(s) ['gama']" in err
    assert not (tmp_path / "summary.json").exists()
    # A negative seed is named, not a traceback from numpy's generator.
    assert main(["run", "paper_test1", "--seed", "-1", "--out", str(tmp_path), "--no-record"]) == 2
    assert "seed must be an integer >= 0, got -1" in capsys.readouterr().err
    assert not (tmp_path / "summary.json").exists()


def test_a_run_with_the_measured_human_says_so_and_differs_from_the_ideal(tmp_path):
    from hair.runner import run_scenario
    from hair.scenario import load_scenario

    scenario = load_scenario("tracking_loss")
    ideal = run_scenario(scenario, seed=1, record=False)
    measured = run_scenario(scenario, seed=1, record=False, human="measured")
    again = run_scenario(scenario, seed=1, record=False, human="measured")
    assert ideal.summary["human"] == "ideal" and measured.summary["human"] == "measured"
    hands = [[o.hand for o in r.observations if o.hand is not None][-1] for r in (ideal, measured, again)]
    assert not np.allclose(hands[0], hands[1]) and np.array_equal(hands[1], hands[2])  # seeded


SUMMARIES = Path(__file__).parent / "data" / "summaries_seed0.json"


def _same(got, want, where: str) -> None:
    """Equal summaries: strings, flags and counts exactly, numbers to 1e-6 (a last-bit difference of
    another CPU's floating point must not fail the comparison; a changed behaviour does)."""
    if isinstance(want, dict):
        assert isinstance(got, dict) and sorted(got) == sorted(want), f"{where}: keys {sorted(got)} != {sorted(want)}"
        for k in want:
            _same(got[k], want[k], f"{where}.{k}")
    elif isinstance(want, list):
        assert isinstance(got, list) and len(got) == len(want), f"{where}: {got!r} != {want!r}"
        for k, (g, w) in enumerate(zip(got, want)):
            _same(g, w, f"{where}[{k}]")
    elif isinstance(want, float) and not isinstance(want, bool):
        assert got == pytest.approx(want, rel=1e-6, abs=1e-6), f"{where}: {got!r} != {want!r}"
    else:
        assert got == want, f"{where}: {got!r} != {want!r}"


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(json.loads(SUMMARIES.read_text())))
def test_a_run_gives_the_summary_it_gave_before(name):
    """The summaries of tests/data/summaries_seed0.json were made by the code just before the hands were
    keyed (right, left) through the trace, the estimate table and the recording; a change that alters
    behaviour must say so by re-making them (python tools/run_digests.py --summaries) in its commit."""
    sys.path.insert(0, str(Path(__file__).parents[1] / "tools"))
    from run_digests import comparable

    want = json.loads(SUMMARIES.read_text())[name]
    _same(comparable(run_scenario(load_scenario(name), seed=0, record=False).summary), want, name)


@pytest.mark.slow
def test_a_rerun_into_the_default_folder_says_it_replaces_it(tmp_path, monkeypatch, capsys):
    from hair.cli import main

    monkeypatch.chdir(tmp_path)
    assert main(["run", "paper_test1", "--no-record", "--quiet"]) == 0
    assert "replacing" not in capsys.readouterr().err
    assert main(["run", "paper_test1", "--no-record", "--quiet"]) == 0
    assert "hair: replacing runs/paper_test1 (the default run folder; give --out DIR to keep earlier runs)" in \
        capsys.readouterr().err
