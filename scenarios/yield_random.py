"""Yield (the paper's first interaction): the arm visits goals at random and gives way to the worker.

The worker reaches cylinder, sphere, cube, cylinder, sphere with pauses; when the estimate says the
worker heads for the arm's goal, the arm stops and picks another. Compare ignore_baseline (same worker,
same seed, an arm blind to the estimate).
"""

from hair.regression.expect import Expect
from hair.robot.safety import AS_THE_PAPER
from hair.robot.supervisor import RobotConfig
from hair.scenario import Scenario
from hair.sim.sensors import SensorConfig


def script(s):
    s.hold(1.0)
    s.visit(("cylinder", "sphere", "cube", "cylinder", "sphere"), hold=1.5)
    s.retract(1.0).hold(1.0)


SCENARIO = Scenario("yield_random", __doc__, layout="paper_arc", script=script,
                    sensors=SensorConfig(hand_noise_m=0.0), robot=RobotConfig(behaviour="yield", safety=AS_THE_PAPER),
                    expect=Expect(reaches_end_right=True, events=(("yielded", None),)))
