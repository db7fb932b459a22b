"""No real arm unguarded: `hair live` with a real arm (--robot alone, --cell with --arm measured) runs the
default layer, and --safety off there needs --unguarded, said in the log."""

import pytest

from hair.cli import build_parser
from hair.cli.live import REAL_ARM_SAFETY, _guard_real_arm
from hair.errors import InvalidInputError


def _args(*argv: str):
    return build_parser().parse_args(["live", *argv])


@pytest.mark.parametrize("argv", [("--goals", "g.json", "--robot", "yield"),
                                  ("--cell", "yield_random", "--arm", "measured"),
                                  ("--cell", "assist", "--arm", "measured", "--robot", "assist")])
def test_a_real_arm_without_safety_runs_the_default_layer(argv):
    args = _args(*argv)
    _guard_real_arm(args)
    assert args.safety == REAL_ARM_SAFETY == "hybrid"


@pytest.mark.parametrize("argv", [("--goals", "g.json", "--robot", "yield", "--safety", "off"),
                                  ("--cell", "yield_random", "--arm", "measured", "--safety", "off")])
def test_safety_off_on_a_real_arm_is_refused_without_unguarded(argv):
    with pytest.raises(InvalidInputError, match="--safety off leaves a real arm unguarded.*--unguarded"):
        _guard_real_arm(_args(*argv))


def test_unguarded_runs_a_real_arm_off_and_says_so(capsys):
    args = _args("--goals", "g.json", "--robot", "yield", "--safety", "off", "--unguarded")
    _guard_real_arm(args)
    assert args.safety == "off"
    assert "UNGUARDED" in capsys.readouterr().err


@pytest.mark.parametrize("argv", [("--goals", "g.json", "--robot", "yield", "--unguarded"),
                                  ("--cell", "yield_random", "--safety", "off", "--unguarded")])
def test_unguarded_alone_or_on_a_simulated_arm_is_refused(argv):
    with pytest.raises(InvalidInputError, match="--unguarded goes with --safety off on a real arm"):
        _guard_real_arm(_args(*argv))


def test_a_simulated_cell_keeps_its_scenarios_mode():
    args = _args("--cell", "yield_random")
    _guard_real_arm(args)
    assert args.safety is None  # the scenario's own (the paper's cell: off), as `hair run` has it


def test_the_intent_of_a_real_arm_is_guarded_by_default():
    """--robot alone builds a guarded intent: the layer's word in every answer, and a frame without the
    arm's measured state holds a protective stop."""
    from helpers import GUARD_BASE, GUARD_GOALS

    from hair.cli.live import _robot

    args = _args("--goals", "g.json", "--robot", "yield")
    _guard_real_arm(args)
    robot = _robot(args, None, GUARD_GOALS, ("right",), GUARD_BASE)
    assert robot.layer is not None and robot.layer.config.mode == "hybrid"


def test_goals_out_of_the_arms_reach_without_a_base_hint_at_robot_base(tmp_path):
    """The cell's goals far from the origin, no --robot-base: the IK error says to give it."""
    from hair.cli.live import _robot
    from hair.robot.kinematics import IKError
    from hair.types import Goal

    args = _args("--goals", "g.json", "--robot", "yield")
    _guard_real_arm(args)
    with pytest.raises(IKError, match="no --robot-base given.*give --robot-base FILE with T_cell_base"):
        _robot(args, None, [Goal("cube", [2.5, 0.0, 0.85])], ("right",), None)
