"""Every bundled scenario says what it must do (Scenario.expect, in the domain's words), and does it: the
same expectations `hair run --expect` and `pytest --hair scenarios/` check."""

import pytest

from hair.cli import main
from hair.expect import Expect, check_expectations
from hair.runner import run_scenario
from hair.scenario import load_scenario, scenario_names

CASES = [(name, preset, seed) for name in scenario_names() for preset in load_scenario(name).expect.presets
         for seed in load_scenario(name).expect.seeds]


def test_every_bundled_scenario_declares_its_expectations():
    assert all(load_scenario(name).expect is not None for name in scenario_names())


@pytest.mark.parametrize("name, preset, seed", CASES, ids=[f"{n}-{p}-{s}" for n, p, s in CASES])
def test_a_bundled_scenario_meets_its_expectations(name, preset, seed):
    scenario = load_scenario(name)
    summary = run_scenario(scenario, seed=seed, preset=preset, record=False).summary
    assert check_expectations(scenario.expect, summary) == []


def test_an_unmet_expectation_is_one_readable_line(tmp_path, capsys):
    summary = run_scenario(load_scenario("paper_test1"), seed=0, record=False).summary
    wrong = Expect(goals_named=("cube", "sphere"), includes=("irrational",), final_state="cube",
                   events=(("reached", None),))
    assert check_expectations(wrong, summary) == [
        "goals named cylinder > cube > sphere, expected cube > sphere", "never named irrational",
        "ends sphere, expected cube", "no robot in this run, expected one"]
    sequence = Expect(states=(("hair", ("unknown", "cylinder", "unknown", "cube", "sphere")), ("paper", ("x",))))
    assert check_expectations(sequence, summary) == [
        "states unknown > cylinder > cube > sphere, expected unknown > cylinder > unknown > cube > sphere (hair preset)"]
    assert check_expectations(Expect(states=(("paper", ("x",)),)), summary) == []  # another preset's: not checked
    assert main(["run", "paper_test1", "--no-record", "--quiet", "--out", str(tmp_path / "a"), "--expect"]) == 0
    assert "expectations of paper_test1: all met" in capsys.readouterr().out
