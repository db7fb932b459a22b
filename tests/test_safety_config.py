"""The safety layer's configuration refuses what would mean no protection, and a layer never assumes the
hand tracking faster than the sensors have it."""

import dataclasses

import pytest

from hair.errors import InvalidInputError
from hair.robot.safety_config import RANGES, SafetyConfig


@pytest.mark.parametrize("field, value, words", [
    ("hand_speed_m_s", 0.0, "safety hand_speed_m_s must be a finite number > 0 and <= 10, got 0.0"),
    ("reaction_s", 0.0, "safety reaction_s must be a finite number > 0 and <= 2, got 0.0"),
    ("latency_s", 0.0, "safety latency_s must be a finite number > 0"),
    ("release_s", 0.0, "safety release_s must be a finite number > 0"),
    ("decel_m_s2", 1e6, "safety decel_m_s2 must be a finite number > 0 and <= 50, got 1000000.0"),
    ("payload_kg", 1e6, "safety payload_kg must be a finite number >= 0 and <= 50"),
    ("intrusion_m", -0.01, "safety intrusion_m must be a finite number >= 0"),
    ("body_speed_m_s", float("nan"), "safety body_speed_m_s must be a finite number"),
])
def test_a_value_that_would_mean_no_protection_is_refused_with_its_range(field, value, words):
    with pytest.raises(InvalidInputError) as err:
        SafetyConfig(**{field: value})
    assert str(err.value) == words or str(err.value).startswith(words)


def test_every_numeric_field_has_a_range_and_the_defaults_lie_in_them():
    numeric = {f.name for f in dataclasses.fields(SafetyConfig) if f.type == "float"}
    assert numeric == set(RANGES)
    SafetyConfig()  # the defaults pass


@pytest.mark.slow
def test_sensors_later_than_the_layer_assumes_raise_its_assumption_and_say_so(capsys):
    from hair.loop import ClosedLoop
    from hair.scenario import load_scenario

    scenario = load_scenario("ssm_lunge")
    slow = dataclasses.replace(scenario, sensors=dataclasses.replace(scenario.sensors, hand_latency_s=0.06))
    loop = ClosedLoop(slow)
    assert loop.scenario.robot.safety.latency_s == pytest.approx(0.06)
    assert "the hand tracking lags 60 ms" in capsys.readouterr().err
    assert ClosedLoop(scenario).scenario.robot.safety.latency_s == pytest.approx(0.045)  # in spec: as it was
