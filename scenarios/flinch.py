"""Flinch: the worker snatches the hand back from the table in fright; the arm stops at once.

The paper wants such gestures of fear read as a stop. The arm carries on once the hand has been calm
for a while.

The arm visits goals at random as in yield_random. The worker reaches the cube, then jerks the hand up
to the chest in a quarter of a second (about 3 m/s towards the head, three times a reach's peak speed),
holds it there, and lowers it again.
"""

from hair.regression.expect import Expect
from hair.robot.safety import AS_THE_PAPER
from hair.robot.supervisor import RobotConfig
from hair.scenario import Scenario
from hair.sim.sensors import SensorConfig

CHEST = (0.25, -0.12, 1.25)


def script(s):
    s.hold(0.8)
    s.reach("cube", duration=1.0).hold(0.6)
    s.reach(CHEST, duration=0.25, pose="open", look=False).hold(1.5)
    s.retract(0.8).hold(2.5)


SCENARIO = Scenario("flinch", __doc__, layout="paper_arc", script=script,
                    sensors=SensorConfig(hand_noise_m=0.003), robot=RobotConfig(behaviour="yield", safety=AS_THE_PAPER),
                    expect=Expect(min_gesture_stops=1, max_gesture_stop_latency_s=1.0, events=(("stopped", None),
                      ("resumed", None))))
