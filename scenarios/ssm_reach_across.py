"""SSM, reach across: the worker reaches across the arm's path to the tray beside the arm's goal.

On the shared bench (speed and separation monitoring): the arm fetches from its feeders and puts down
on the trays; the worker picks its parts and, twice, reaches over to a tray while the arm works beside
it. The safety layer slows the arm as the hand comes near and stops it if it comes too near; ``yield``
gives the tray the worker heads for, and the work near the path there, to the worker.
"""

from hair.regression.expect import Expect
from hair.robot.safety import SafetyConfig
from hair.robot.supervisor import RobotConfig
from hair.scenario import Scenario
from hair.sim.sensors import SensorConfig

ARM_GOALS = ("feeder_left", "feeder_right", "tray_left", "tray_right")


def script(s):
    s.hold(1.0)
    s.reach("part_right", duration=1.0).hold(0.8)
    s.lift(0.08).reach("tray_left", duration=1.3).hold(1.2)
    s.retract(1.0).hold(1.5)
    s.reach("part_left", duration=1.0).hold(0.8)
    s.lift(0.08).reach("tray_right", duration=1.2).hold(1.2)
    s.retract(1.0).hold(2.0)


SCENARIO = Scenario("ssm_reach_across", __doc__, layout="shared_bench", script=script,
                    sensors=SensorConfig(hand_noise_m=0.002, hand_latency_s=0.045),
                    robot=RobotConfig(behaviour="yield", goals=ARM_GOALS, keep_clear_m=0.6,
                                      safety=SafetyConfig(mode="scale")),
                    expect=Expect(reaches_end_right=True, max_violations=0, max_contacts=0, seeds=(0, 1)))
