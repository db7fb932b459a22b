"""Assist (the paper's teleoperation use): the arm moves to hover above the worker's estimated goal.

The worker indicates cylinder, sphere, cube, cylinder, sphere in turn (reaching towards each and staying
there), and the arm follows; it holds where it is while the estimate is unknown or irrational.
"""

from hair.regression.expect import Expect
from hair.robot.safety import AS_THE_PAPER
from hair.robot.supervisor import RobotConfig
from hair.scenario import Scenario
from hair.sim.sensors import SensorConfig


def script(s):
    s.hold(1.0)
    s.visit(("cylinder", "sphere", "cube", "cylinder", "sphere"), hold=2.5)


SCENARIO = Scenario("assist", __doc__, layout="paper_arc", script=script,
                    sensors=SensorConfig(hand_noise_m=0.0), robot=RobotConfig(behaviour="assist", safety=AS_THE_PAPER),
                    expect=Expect(reaches_end_right=True, events=(("reached", "cylinder"), ("reached", "sphere"))))
