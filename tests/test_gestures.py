"""The stop gesture holds the arm with a stop of its own: registered while a protective stop holds it,
released by the gesture alone."""

import numpy as np

from hair.robot.gestures import Gestures
from hair.robot.planning import JointState
from hair.robot.schedule import ArmSchedule
from hair.robot.supervisor import RobotConfig, Supervisor
from hair.robot.ur5 import HOME_QPOS
from hair.types import Action

HOME = np.array(HOME_QPOS)
GOAL_Q = {"a": HOME + [0.4, 0.2, -0.2, 0.0, 0.0, 0.0], "b": HOME + [-0.4, 0.2, -0.2, 0.0, 0.0, 0.0]}


def _action(t: float, label: str) -> Action:
    return Action(t, label, np.zeros(6), True)


def _pair() -> tuple[Supervisor, Gestures]:
    config = RobotConfig(behaviour="yield")
    sup = Supervisor(config, GOAL_Q, ArmSchedule(JointState.at_rest(HOME)), np.random.default_rng(0))
    return sup, Gestures(sup, config, {"a": np.zeros(3), "b": np.ones(3)})


def test_a_gesture_during_a_protective_stop_keeps_the_arm_stopped_when_the_protective_stop_ends():
    sup, gestures = _pair()
    sup.stop(1.0, "protective stop", by="safety")
    gestures.gesture(1.1, _action(1.1, "stop"))  # the worker raises the hand while the layer holds the arm
    assert gestures.stopped and gestures.stops == [1.1] and sup.stopped_by("gesture")
    sup.resume(1.5, by="safety")  # the layer's margin holds again
    assert sup.stopped, "the protective stop's release released the worker's stop gesture too"
    for k in range(60):  # the hand lowered for release_s: the gesture, and only it, resumes
        gestures.gesture(2.0 + k / 60, _action(2.0 + k / 60, "open"))
    assert not sup.stopped


def test_the_gestures_release_never_releases_another_stop():
    sup, gestures = _pair()
    gestures.gesture(1.0, _action(1.0, "stop"))
    sup.stop(1.2, "operator", by="operator")
    for k in range(60):
        gestures.gesture(2.0 + k / 60, _action(2.0 + k / 60, "open"))
    assert not gestures.stopped and sup.stopped and sup.stopped_by("operator")
