"""Both hands beside the arm: the right hand holds the sphere, the left works, the arm gives way to both.

The right hand rests on the sphere while the left reaches the cylinder and then the cube, and the arm
visits goals at random. The estimate follows the hand that moves; a goal a measured hand is at is the
worker's too (``RobotConfig.avoid_hands``), so ``yield`` keeps away from the held sphere as well: zero
conflicts with either hand (``robot.conflicts``), where an arm blind to the hands has some in every seed
(``python tools/bench_robot.py``).
"""

from hair.regression.expect import Expect
from hair.robot.safety import AS_THE_PAPER
from hair.robot.supervisor import RobotConfig
from hair.scenario import Scenario
from hair.sim.sensors import SensorConfig


def script(s):
    s.hold(0.5)
    s.reach("sphere", duration=1.2).hold(0.6)
    s.reach("cylinder", duration=1.2, hand="left").hold(2.5)
    s.lift(0.05, duration=0.15, hand="left")
    s.reach("cube", duration=1.2, hand="left").hold(2.5)
    s.retract(0.8, hand="left").hold(1.0)
    s.retract(0.8).hold(1.0)


SCENARIO = Scenario("two_hands_yield", __doc__, layout="paper_arc", script=script,
                    sensors=SensorConfig(hand_noise_m=0.002), robot=RobotConfig(behaviour="yield", safety=AS_THE_PAPER),
                    expect=Expect(reaches_end_right=True, events=(("cleared", None),), max_contacts=0))
