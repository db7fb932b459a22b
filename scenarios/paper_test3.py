"""Paper test 3: sphere, cube, cylinder, a full turn facing away from every goal, back to the sphere.

Lifts between objects and a still-reporting hand tracker as in paper_test1; the hand is carried round
with the body during the turn.
"""

import math

from hair.regression.expect import Expect
from hair.scenario import Scenario
from hair.sim.sensors import SensorConfig


def script(s):
    s.hold(0.5)
    s.visit(("sphere", "cube", "cylinder"))
    s.retract(1.0)
    s.turn_body(2 * math.pi, duration=5.0)
    s.hold(0.5)
    s.reach("sphere", duration=1.2).hold(0.8)


SCENARIO = Scenario("paper_test3", __doc__, layout="paper_arc", script=script, sensors=SensorConfig(hand_noise_m=0.0),
                    expect=Expect(includes=("irrational",), final_state="sphere", reaches_end_right=True,
                      max_wrong_commits=0.0, presets=("hair", "paper"),
                      # the paper's reading: the goals in order with unknown between them, irrational while
                      # facing away (9.9-10.7 s: the body turned more than 126 degrees from the goals), the
                      # sphere at the end; hair holds each goal until the next and goes irrational less long
                      # (its gaze-only updates see the side goals at 60-90 degrees)
                      states=(("paper", ("unknown", "sphere", "unknown", "cube", "unknown", "cylinder", "unknown",
                                         "irrational", "unknown", "cylinder", "irrational", "unknown", "sphere")),
                              ("hair", ("unknown", "sphere", "cube", "cylinder", "irrational", "sphere", "cube",
                                        "cylinder", "sphere"))),
                      during=(("paper", 9.9, 10.7, "irrational", 0.5), ("hair", 9.9, 10.7, "irrational", 0.3))))
