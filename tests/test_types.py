import numpy as np
import pytest

from hair.errors import InvalidInputError
from hair.types import Estimate, Goal, Observation


def test_goal_position_is_a_read_only_copy():
    src = [0.1, 0.2, 0.3]
    goal = Goal("cube", src)
    src[0] = 9.0
    assert goal.position.tolist() == [0.1, 0.2, 0.3]
    with pytest.raises(ValueError):
        goal.position[0] = 1.0


@pytest.mark.parametrize(
    "position, fragment",
    [([0.0, np.nan, 0.0], "finite"), ([0.0, 0.0], "shape (3,)"), ("abc", "3-vector"), ([0, 0, np.inf], "finite")],
)
def test_goal_rejects_bad_position_naming_the_goal(position, fragment):
    with pytest.raises(InvalidInputError, match=r"Goal\('cube'\)\.position") as info:
        Goal("cube", position)
    assert fragment in str(info.value)


@pytest.mark.parametrize("name", ["", "unknown", "irrational", 3])
def test_goal_rejects_empty_reserved_or_non_string_id(name):
    with pytest.raises(InvalidInputError, match="Goal.id"):
        Goal(name, [0, 0, 0])


def test_observation_normalises_gaze():
    obs = Observation(0.0, [0, 0, 0], [0, 0, 1], [0, 0, -2])
    assert obs.gaze.tolist() == [0.0, 0.0, -1.0]


def test_observation_rejects_zero_gaze_with_its_value():
    with pytest.raises(InvalidInputError, match=r"gaze must be a non-zero direction, got \[0.0, 0.0, 0.0\]"):
        Observation(0.0, [0, 0, 0], [0, 0, 1], [0, 0, 0])


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(hand=[0, np.nan, 0]), "Observation.hand"),
        (dict(hand=[[0, 0, 0]]), "Observation.hand"),
        (dict(head=[0, 0, 1], gaze=[1, np.inf, 0]), "Observation.gaze"),
        (dict(head=[0, 0], gaze=[1, 0, 0]), "Observation.head"),
        (dict(head=[0, 0, 1]), "given together"),
        (dict(left_hand=[0, 0]), "Observation.left_hand must have shape"),
        (dict(keypoints=np.zeros((20, 3))), r"Observation.keypoints must have shape \(21, 3\), got \(20, 3\)"),
        (dict(left_keypoints=np.full((21, 3), np.nan)), r"Observation.left_keypoints must be finite; keypoints \[0, 1,"),
        (dict(left_keypoints="abc"), "Observation.left_keypoints must be numbers"),
    ],
)
def test_observation_rejects_bad_vectors_naming_the_field(kwargs, field):
    with pytest.raises(InvalidInputError, match=field):
        Observation(0.0, **kwargs)


def test_observation_rejects_non_finite_time():
    with pytest.raises(InvalidInputError, match="Observation.t must be finite"):
        Observation(float("nan"))


def test_estimate_prob_by_label_and_goal_property():
    e = Estimate(0.0, np.array([0.1, 0.6, 0.2, 0.1]), ("a", "b"), "b", True, np.zeros(2))
    assert e.labels == ("a", "b", "unknown", "irrational")
    assert e.prob("unknown") == pytest.approx(0.2)
    assert e.goal == "b"
    with pytest.raises(InvalidInputError, match="one of"):
        e.prob("c")


def _foreign_imports(modules: str, inside: tuple[str, ...]) -> str:
    """What importing ``modules`` (comma-separated) in a fresh interpreter pulls in of the simulator,
    robot, recording and plotting packages, or of the hair modules ``inside``; "[]" when nothing."""
    import subprocess
    import sys

    code = (f"import sys, {modules}; bad = sorted(m for m in sys.modules if m.split('.')[0] in ('mujoco', "
            f"'pinocchio', 'ruckig', 'rerun', 'matplotlib', 'dm_control') or m.startswith({inside!r})); print(bad)")
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()


def test_the_estimation_package_needs_numpy_alone():
    """hair.estimation (goal estimator, hand actions, peers), hair.formats.trace, hair.formats.estimates and hair.live.stream never import the
    simulator, the robot, recording or plotting: they run on recorded or live HMD data wherever numpy
    runs."""
    modules = "hair.estimation, hair.estimation.actions, hair.estimation.baselines, hair.formats.trace, hair.formats.estimates, hair.live.stream"
    assert _foreign_imports(modules, ("hair.sim", "hair.robot", "hair.record")) == "[]"


def test_perception_depends_on_numpy_and_small_gicp_alone():
    """Referencing and goal detection run on real HMD data: nothing of the simulator, robot or Rerun."""
    assert _foreign_imports("hair.perception", ("hair.sim", "hair.robot", "hair.record", "hair.sim.survey")) == "[]"


def test_check_number_names_the_field_value_and_range():
    from hair.types import check_number

    assert check_number(3, "x", 0.0) == 3.0
    with pytest.raises(InvalidInputError, match=r"margin must be a finite number > 0, got 0.0"):
        check_number(0.0, "margin", 0.0, low_open=True)
    with pytest.raises(InvalidInputError, match=r"share must be a finite number >= 0 and <= 1, got 1.5"):
        check_number(1.5, "share", 0.0, 1.0)
    for bad in (float("nan"), float("inf"), "3", None, True):
        with pytest.raises(InvalidInputError, match="yaw must be a finite number"):
            check_number(bad, "yaw")
