"""Paper test 1: cylinder, cube, sphere, left to right (Puljiz et al. 2021, Experiments).

The worker lifts the hand off each object before heading for the next, as a hand moving between objects
does; the hand tracker reports a resting hand as still (no jitter), as the paper's HMD did.
"""

from hair.regression.expect import Expect
from hair.scenario import Scenario
from hair.sim.sensors import SensorConfig


def script(s):
    s.hold(0.5)
    s.visit(("cylinder", "cube", "sphere"))


SCENARIO = Scenario("paper_test1", __doc__, layout="paper_arc", script=script, sensors=SensorConfig(hand_noise_m=0.0),
                    expect=Expect(goals_named=("cylinder", "cube", "sphere"), reaches_end_right=True,
                      max_wrong_commits=0.0, presets=("hair", "paper"),
                      # the paper's reading: unknown between the goals (its Experiments section)
                      states=(("paper", ("unknown", "cylinder", "unknown", "cube", "unknown", "sphere")),
                              ("hair", ("unknown", "cylinder", "cube", "sphere")))))
