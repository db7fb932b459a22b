"""Stop gesture: the worker shows a flat hand, palm to the robot; the arm stops until it is lowered.

The arm stops jerk-limited and stays stopped while the gesture is held, and carries on once the hand
is lowered.

The arm visits goals at random as in yield_random; the worker raises the stop gesture twice, once while
the arm is under way and once while it dwells, and reaches the cube in between. The summary's
``robot.gesture_stops`` and ``robot.gesture_stop_latency_s`` (classified gesture -> arm at rest) and
``action_latency_s`` (gesture shown -> classified) measure it.
"""

from hair.regression.expect import Expect
from hair.robot.safety import AS_THE_PAPER
from hair.robot.supervisor import RobotConfig
from hair.scenario import Scenario
from hair.sim.sensors import SensorConfig

STOP_HAND = (0.38, -0.12, 1.32)  # in front of the right shoulder, at chin height


def script(s):
    s.hold(1.2)
    s.reach(STOP_HAND, duration=0.6, pose="stop", look=False).hold(2.0)
    s.retract(0.8).hold(1.5)
    s.visit(("cube",), hold=1.0)
    s.retract(1.0).hold(0.8)
    s.reach(STOP_HAND, duration=0.6, pose="stop", look=False).hold(1.5)
    s.retract(0.8).hold(2.0)


SCENARIO = Scenario("stop_gesture", __doc__, layout="paper_arc", script=script,
                    sensors=SensorConfig(hand_noise_m=0.003), robot=RobotConfig(behaviour="yield", safety=AS_THE_PAPER),
                    expect=Expect(min_gesture_stops=2, max_gesture_stop_latency_s=1.0,
                       events=(("stopped", None), ("resumed", None), ("stopped", None), ("resumed", None))))
