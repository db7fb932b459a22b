"""SSM, lunge: the worker's hand shoots at 2 m/s from rest to the arm's feeder while the arm works.

On the shared bench the worker rests, then lunges for the right feeder, the arm's own goal, at the
speed ISO 13855 assumes for a hand (2 m/s at its peak): the safety layer has to stop the arm in time.
"""

from hair.regression.expect import Expect
from hair.robot.safety import SafetyConfig
from hair.robot.supervisor import RobotConfig
from hair.scenario import Scenario
from hair.sim.sensors import SensorConfig

ARM_GOALS = ("feeder_left", "feeder_right", "tray_left", "tray_right")
FEEDER_GRASP = (1.5, -0.35, 0.82)
LUNGE_PEAK_M_S = 2.0


def script(s):
    s.hold(2.5)
    # A minimum-jerk move peaks at 1.875 x its mean speed: from rest (0.22, -0.22, 0.95) to the
    # feeder, 0.81 m, at a 2 m/s peak takes 0.76 s.
    distance = sum((a - b) ** 2 for a, b in zip(FEEDER_GRASP, (0.22, -0.22, 0.95))) ** 0.5
    s.reach(FEEDER_GRASP, duration=1.875 * distance / LUNGE_PEAK_M_S, pose="open", look=False).hold(1.0)
    s.retract(1.0).hold(2.5)


SCENARIO = Scenario("ssm_lunge", __doc__, layout="shared_bench", script=script,
                    sensors=SensorConfig(hand_noise_m=0.002, hand_latency_s=0.045),
                    robot=RobotConfig(behaviour="yield", goals=ARM_GOALS, keep_clear_m=0.6,
                                      safety=SafetyConfig(mode="scale")),
                    expect=Expect(max_violations=0, max_contacts=0, seeds=(0, 1)))
