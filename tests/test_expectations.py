"""Every bundled scenario says what it must do (Scenario.expect, in the domain's words), and does it: the
same expectations `hair run --expect` and `pytest --hair scenarios/` check."""

import copy

import pytest

from hair.cli import main
from hair.errors import InvalidInputError, UnknownNameError
from hair.regression.expect import Expect, check_expectations
from hair.runner import run_scenario, summary_schema
from hair.scenario import load_scenario, scenario_names

CASES = [(name, preset, seed) for name in scenario_names() for preset in load_scenario(name).expect.presets
         for seed in load_scenario(name).expect.seeds]


def test_every_bundled_scenario_declares_its_expectations():
    assert all(load_scenario(name).expect is not None for name in scenario_names())


@pytest.mark.slow
@pytest.mark.parametrize("name, preset, seed", CASES, ids=[f"{n}-{p}-{s}" for n, p, s in CASES])
def test_a_bundled_scenario_meets_its_expectations(name, preset, seed):
    scenario = load_scenario(name)
    summary = run_scenario(scenario, seed=seed, preset=preset, record=False).summary
    assert check_expectations(scenario.expect, summary) == []
    assert _summary_errors(summary) == []  # and its summary.json is what hair/schemas/summary.schema.json says


def _summary_errors(summary: dict) -> list[str]:
    import jsonschema

    validator = jsonschema.Draft202012Validator(summary_schema())
    return [f"{'/'.join(map(str, e.absolute_path)) or 'summary'}: {e.message}" for e in validator.iter_errors(summary)]


def test_the_summary_schema_holds_a_run_that_failed_while_being_set_up_and_refuses_a_broken_summary(tmp_path):
    import dataclasses
    import json

    broken = dataclasses.replace(load_scenario("paper_test1"), layout="no_such_layout")
    with pytest.raises(UnknownNameError):
        run_scenario(broken, seed=0, out=tmp_path, record=False)
    failed = json.loads((tmp_path / "summary.json").read_text())
    assert failed["status"] == "failed" and _summary_errors(failed) == []
    summary = run_scenario(load_scenario("paper_test1"), seed=0, record=False).summary
    assert _summary_errors({**summary, "samples": -1}) == ["samples: -1 is less than the minimum of 0"]
    assert _summary_errors({k: v for k, v in summary.items() if k != "reaches"}) == ["summary: 'reaches' is a required property"]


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
    assert "expectations of paper_test1 at seed 0: all met" in capsys.readouterr().out


@pytest.fixture(scope="module")
def gesture_run():
    return run_scenario(load_scenario("stop_gesture"), seed=0, record=False).summary


def _perturbed(summary, kind):
    """A copy of a stop_gesture run changed so that the expectation ``kind`` no longer holds."""
    s = copy.deepcopy(summary)
    if kind == "reaches_end_right":
        s["reaches"][0]["final_estimate"] = "sphere"
    elif kind == "max_wrong_commits":
        s["metrics"]["wrong_commits"] = 0.5
    elif kind == "excludes":
        s["states"].append([s["states"][-1][1], s["states"][-1][1] + 1.0, "cylinder"])
    elif kind == "during":
        s["states"] = [[a, b, "unknown" if 6.0 <= a < 7.3 else st] for a, b, st in s["states"]]
    elif kind == "min_gesture_stops":
        s["robot"]["gesture_stops"] = s["robot"]["gesture_stops"][:1]
    elif kind == "max_gesture_stop_latency_s":
        s["robot"]["gesture_stop_latency_s"] = [0.5, 1.4]
    elif kind in ("max_violations", "max_contacts"):
        s["safety"][kind.removeprefix("max_")] += 1
    return s


KINDS = {"reaches_end_right": True, "max_wrong_commits": 0.0, "excludes": ("cylinder",),
         "during": (("hair", 6.5, 7.3, "cube", 0.5),), "min_gesture_stops": 2, "max_gesture_stop_latency_s": 1.0,
         "max_violations": None, "max_contacts": None}  # these two: the run's own figures


@pytest.mark.slow
@pytest.mark.parametrize("kind", list(KINDS))
def test_every_expectation_kind_fails_on_a_run_changed_to_break_it(gesture_run, kind):
    value = KINDS[kind] if KINDS[kind] is not None else gesture_run["safety"][kind.removeprefix("max_")]
    expect = Expect(**{kind: value})
    assert check_expectations(expect, gesture_run) == []
    failed = check_expectations(expect, _perturbed(gesture_run, kind))
    assert len(failed) == 1, failed


@pytest.mark.parametrize("fields, message", [
    ({"max_wrong_commits": -0.1}, r"expect.max_wrong_commits must be a number in \[0, 1\], got -0.1"),
    ({"max_gesture_stop_latency_s": float("nan")}, "expect.max_gesture_stop_latency_s must be a number"),
    ({"min_segment_s": "0.2"}, "expect.min_segment_s must be a finite number >= 0 \\[s\\], got '0.2'"),
    ({"max_violations": 1.5}, "expect.max_violations must be an integer >= 0, got 1.5"),
    ({"seeds": ()}, r"expect.seeds must be one or more integers >= 0, got \(\)"),
    ({"goals_named": "cube"}, "expect.goals_named must be a tuple of names, got 'cube'"),
    ({"events": (("arrived", None),)}, r"expect.events: .* kind one of .*'chosen'.* got \('arrived', None\)"),
    ({"states": (("hair",),)}, r"expect.states: each entry must be \(preset, \(state, ...\)\), got \('hair',\)"),
    ({"during": (("hair", 2.0, 1.0, "cube", 0.5),)}, r"expect.during: .* got \('hair', 2.0, 1.0, 'cube', 0.5\)"),
])
def test_a_malformed_expectation_is_refused_naming_the_field(fields, message):
    with pytest.raises(InvalidInputError, match=message):
        Expect(**fields)


def test_a_scenario_file_whose_expectation_names_a_goal_its_layout_lacks_is_refused(tmp_path):
    path = tmp_path / "mine.py"
    path.write_text("from hair.regression.expect import Expect\nfrom hair.scenario import Scenario\n\n"
                    "SCENARIO = Scenario('mine', 'a reach', layout='paper_arc', script=lambda s: s.reach('cube'),\n"
                    "                    expect=Expect(final_state='mug'))\n")
    with pytest.raises(UnknownNameError, match=r"mine.py: expect.final_state: unknown goal or state 'mug'; "
                                                r"the layout's goals: \['cube', 'cylinder', 'sphere'\]"):
        load_scenario(str(path))
    path.write_text(path.read_text().replace("final_state='mug'", "max_contacts=-1"))
    with pytest.raises(InvalidInputError, match=r"mine.py: expect.max_contacts must be an integer >= 0, got -1"):
        load_scenario(str(path))


@pytest.mark.slow
def test_expect_says_which_seed_it_checked_and_how_to_check_the_declared_others(tmp_path, capsys):
    from hair.cli import main

    assert main(["run", "attack_elbow", "--no-record", "--quiet", "--out", str(tmp_path / "a"), "--expect"]) == 0
    out = capsys.readouterr().out
    assert "expect: checked at seed 0; the scenario declares seeds [0, 1]" in out
    assert "pytest --hair scenarios/ -k attack_elbow" in out and "expectations of attack_elbow at seed 0" in out
