import json

import pytest

from hair.errors import InvalidInputError, UnknownNameError
from hair.sim.layout import GoalObject, load_layout


def test_grasp_point_sits_on_top_of_the_object():
    cube = load_layout("paper_arc").object("cube")
    assert cube.grasp_point[2] == pytest.approx(cube.position[2] + 0.03 + 0.012)
    assert load_layout("paper_arc").goals[1].position.tolist() == list(cube.grasp_point)


def test_unknown_layout_and_goal_list_what_exists():
    with pytest.raises(UnknownNameError, match=r"layouts: \['paper_arc', 'shared_bench', 'table_six'\]"):
        load_layout("nope")
    with pytest.raises(UnknownNameError, match=r"goals: \['cylinder', 'cube', 'sphere'\]"):
        load_layout("paper_arc").object("ball")


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        (dict(shape="cone"), "shape must be one of"),
        (dict(size=(0.03,)), "a box needs 3 positive sizes"),
        (dict(rgba=(1, 0, 0)), "rgba must be 4 values"),
        (dict(position=(0, 0, float("nan"))), "position must be finite"),
    ],
)
def test_bad_goal_objects_are_rejected(kwargs, fragment):
    base = dict(name="g", shape="box", size=(0.03, 0.03, 0.03), rgba=(1, 0, 0, 1), position=(0.5, 0, 0.8))
    base.update(kwargs)
    with pytest.raises(InvalidInputError, match=fragment):
        GoalObject(**base)


def test_a_broken_layout_file_is_a_clear_error(tmp_path):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps({"goals": [{"name": "a"}]}))
    with pytest.raises(InvalidInputError, match="bad.json is broken"):
        load_layout(path)
