"""SSM, shared goal: the worker reaches for the tray the arm is working at.

On the shared bench the arm works between its feeders and the two trays; the worker puts its parts
on the trays in turn, so again and again its hand heads for the tray the arm is at or about to go to.
"""

from hair.regression.expect import Expect
from hair.robot.safety import SafetyConfig
from hair.robot.supervisor import RobotConfig
from hair.scenario import Scenario
from hair.sim.sensors import SensorConfig

ARM_GOALS = ("feeder_left", "feeder_right", "tray_left", "tray_right")


def script(s):
    s.hold(0.8)
    for part, tray in (("part_left", "tray_left"), ("part_right", "tray_right"), ("part_left", "tray_left"),
                       ("part_right", "tray_right")):
        s.reach(part, duration=0.9).hold(0.5)
        s.lift(0.08).reach(tray, duration=0.9).hold(0.7)
        s.retract(0.8).hold(0.8)


SCENARIO = Scenario("ssm_shared_goal", __doc__, layout="shared_bench", script=script,
                    sensors=SensorConfig(hand_noise_m=0.002, hand_latency_s=0.045),
                    robot=RobotConfig(behaviour="yield", goals=ARM_GOALS, keep_clear_m=0.6,
                                      safety=SafetyConfig(mode="scale")),
                    expect=Expect(reaches_end_right=True, events=(("yielded", None),), max_violations=0,
                      max_contacts=0, seeds=(0, 1)))
