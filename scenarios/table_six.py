"""Six goals on the table top: the worker reaches four of them, near and far, left and right.

Goals 25 cm apart in two rows; with the paper's parameters the estimator needs gaze to tell them apart.
"""

from hair.regression.expect import Expect
from hair.scenario import Scenario
from hair.sim.sensors import SensorConfig


def script(s):
    s.hold(0.5)
    s.visit(("cube_centre", "capsule_far_left", "sphere_right", "box_far_right"), duration=1.3)


SCENARIO = Scenario("table_six", __doc__, layout="table_six", script=script, sensors=SensorConfig(hand_noise_m=0.0),
                    expect=Expect(goals_named=("cube_centre", "capsule_far_left", "sphere_right",
                      "box_far_right"), reaches_end_right=True))
