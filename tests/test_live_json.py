"""The live frames' JSON (hair.live.frame_json): orjson's speed, the standard library's reading where it refuses."""

import json
import math

import numpy as np
import pytest

from hair.live import frame_json


def test_strict_json_reads_as_the_standard_library_reads_it():
    text = '{"t": 0.1, "head": {"position": [1, 2.5, -3e-3]}, "hands": null, "name": "é"}'
    assert frame_json.loads(text) == json.loads(text)
    assert frame_json.loads(text.encode()) == json.loads(text)


def test_nan_and_infinity_are_read_so_the_checks_after_can_name_the_field():
    frame = frame_json.loads('{"t": NaN, "x": [Infinity, -Infinity]}')
    assert math.isnan(frame["t"]) and frame["x"] == [math.inf, -math.inf]


def test_a_broken_frame_raises_the_standard_librarys_error_saying_where():
    with pytest.raises(json.JSONDecodeError, match="line 1 column"):
        frame_json.loads('{"t": 0.1,')


def test_answers_are_text_with_numpy_values_and_strict_json_for_non_finite_ones():
    text = frame_json.dumps({"probs": np.array([0.25, 0.75]), "t": np.float64(1.5), "bad": math.nan})
    assert isinstance(text, str)
    assert json.loads(text) == {"probs": [0.25, 0.75], "t": 1.5, "bad": None}
