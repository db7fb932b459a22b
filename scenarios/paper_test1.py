"""Paper test 1: cylinder, cube, sphere, left to right (Puljiz et al. 2021, Experiments).

The worker lifts the hand off each object before heading for the next, as a hand moving between objects
does; the hand tracker reports a resting hand as still (no jitter), as the paper's HMD did.
"""

from hair.scenario import Scenario
from hair.sim.sensors import SensorConfig


def script(s):
    s.hold(0.5)
    for k, goal in enumerate(("cylinder", "cube", "sphere")):
        if k:
            s.lift(0.05, duration=0.15)
        s.reach(goal, duration=1.2).hold(0.8)


SCENARIO = Scenario("paper_test1", __doc__, layout="paper_arc", script=script, sensors=SensorConfig(hand_noise_m=0.0))
