"""Paper test 2: cube, cylinder, cube, sphere (Puljiz et al. 2021, Experiments).

Lifts between objects and a still-reporting hand tracker as in paper_test1.
"""

from hair.regression.expect import Expect
from hair.scenario import Scenario
from hair.sim.sensors import SensorConfig


def script(s):
    s.hold(0.5)
    s.visit(("cube", "cylinder", "cube", "sphere"))


SCENARIO = Scenario("paper_test2", __doc__, layout="paper_arc", script=script, sensors=SensorConfig(hand_noise_m=0.0),
                    expect=Expect(goals_named=("cube", "cylinder", "cube", "sphere"), reaches_end_right=True,
                      max_wrong_commits=0.0, presets=("hair", "paper"),
                      # the paper's reading: unknown between the goals (its Experiments section)
                      states=(("paper", ("unknown", "cube", "unknown", "cylinder", "unknown", "cube", "unknown",
                                         "sphere")),
                              ("hair", ("unknown", "cube", "cylinder", "cube", "sphere")))))
