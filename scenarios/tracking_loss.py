"""Tracking loss: hand tracking is lost for half a second in the middle of a reach for the cube.

The estimate must stand while the hand is unseen (no update without a hand) and resume afterwards.
"""

from hair.regression.expect import Expect
from hair.scenario import Scenario
from hair.sim.sensors import SensorConfig

LOST_AT, LOST_FOR = 1.2, 0.5  # [s]: from 0.6 s into the 1.6 s reach that starts at 0.6 s


def script(s):
    s.hold(0.6)
    s.lose_tracking(LOST_FOR, at=LOST_AT)
    s.reach("cube", duration=1.6).hold(0.8)


SCENARIO = Scenario("tracking_loss", __doc__, layout="paper_arc", script=script, sensors=SensorConfig(hand_noise_m=0.0),
                    expect=Expect(goals_named=("cube",), reaches_end_right=True))
