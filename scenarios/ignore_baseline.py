"""Baseline: the arm runs yield_random's random goal sequence blind to the worker (same worker, same seed).

What the estimator buys shows as the conflicts here that yield_random avoids.
"""

from hair.regression.expect import Expect
from hair.robot.safety import AS_THE_PAPER
from hair.robot.supervisor import RobotConfig
from hair.scenario import Scenario, load_scenario

_YIELD = load_scenario("yield_random")

SCENARIO = Scenario("ignore_baseline", __doc__, layout=_YIELD.layout, script=_YIELD.script,
                    sensors=_YIELD.sensors, robot=RobotConfig(behaviour="ignore", safety=AS_THE_PAPER),
                    expect=Expect(reaches_end_right=True, events=(("reached", None),)))
