"""Six goals on the table top: the worker reaches four of them, near and far, left and right.

Goals 25 cm apart in two rows; with the paper's parameters the estimator needs gaze to tell them apart.
"""

from hair.scenario import Scenario
from hair.sim.sensors import SensorConfig


def script(s):
    s.hold(0.5)
    for k, goal in enumerate(("cube_centre", "capsule_far_left", "sphere_right", "box_far_right")):
        if k:
            s.lift(0.05, duration=0.15)
        s.reach(goal, duration=1.3).hold(0.8)


SCENARIO = Scenario("table_six", __doc__, layout="table_six", script=script, sensors=SensorConfig(hand_noise_m=0.0))
