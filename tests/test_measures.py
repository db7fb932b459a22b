"""The run's safety measures: counts that agree with each other, and an unguarded run that says why it
shows contacts."""

import pytest

from hair.robot.measures import UNGUARDED_NOTE
from hair.runner import run_scenario
from hair.scenario import load_scenario


@pytest.mark.slow
@pytest.mark.parametrize("name, guarded", [("stop_gesture", False), ("ssm_lunge", True)])
def test_contact_counts_agree_and_an_unguarded_run_says_why_it_shows_them(name, guarded):
    s = run_scenario(load_scenario(name), seed=0, record=False).summary["safety"]
    assert s["contacts_above_permissible"] <= s["contacts_arm_moving"] <= s["contacts"]
    assert s["head_contacts"] <= s["contacts"]
    assert ("note" in s) is not guarded
    if not guarded:
        assert s["note"] == UNGUARDED_NOTE and s["contacts"] > 0
