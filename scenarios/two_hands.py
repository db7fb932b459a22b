"""Both hands: the right hand rests on the sphere while the left reaches the cylinder, then the cube.

The worker reaches the sphere with the right hand and leaves it there (holding it), reaches the cylinder
with the left, withdraws the right, and moves the left on to the cube. The estimator follows the hand
that moves (``TwoHandEstimator``; the estimate table's ``hand`` column, ``estimate/hand`` in the
recording), so the resting hand does not mask the other's reach.
"""

from hair.regression.expect import Expect
from hair.scenario import Scenario
from hair.sim.sensors import SensorConfig


def script(s):
    s.hold(0.5)
    s.reach("sphere", duration=1.2).hold(0.8)
    s.reach("cylinder", duration=1.2, hand="left").hold(0.8)
    s.retract(0.8).hold(0.5)
    s.lift(0.05, duration=0.15, hand="left")
    s.reach("cube", duration=1.2, hand="left").hold(0.8)
    s.retract(0.8, hand="left").hold(0.3)


SCENARIO = Scenario("two_hands", __doc__, layout="paper_arc", script=script, sensors=SensorConfig(hand_noise_m=0.002),
                    expect=Expect(goals_named=("sphere", "cylinder", "cube"), reaches_end_right=True))
