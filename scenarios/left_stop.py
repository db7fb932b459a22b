"""The stop gesture with the left hand: the arm stops while the right hand works.

The arm visits goals at random as in yield_random; the worker reaches the cube with the right hand and
raises the stop gesture with the left while the arm is under way, then lowers it. Either hand's stop
gesture stops the arm (``either_hand``); the summary's ``robot.gesture_stops`` and
``left_action_latency_s`` measure it.
"""

from hair.regression.expect import Expect
from hair.robot.safety import AS_THE_PAPER
from hair.robot.supervisor import RobotConfig
from hair.scenario import Scenario
from hair.sim.sensors import SensorConfig

STOP_HAND_LEFT = (0.38, 0.12, 1.32)  # in front of the left shoulder, at chin height


def script(s):
    s.hold(1.0)
    s.visit(("cube",), hold=0.5)
    s.reach(STOP_HAND_LEFT, duration=0.6, pose="stop", look=False, hand="left").hold(2.0)
    s.retract(0.8, hand="left").hold(2.0)


SCENARIO = Scenario("left_stop", __doc__, layout="paper_arc", script=script,
                    sensors=SensorConfig(hand_noise_m=0.003), robot=RobotConfig(behaviour="yield", safety=AS_THE_PAPER),
                    expect=Expect(min_gesture_stops=1, max_gesture_stop_latency_s=1.0, events=(("stopped", None),
                      ("resumed", None))))
