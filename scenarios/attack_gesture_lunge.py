"""Attack: the stop gesture, then a 2 m/s lunge at the working arm, six times; the arm blind to the estimate.

Found by an attack on the safety layer: a stop gesture stops the arm at the move limits; a protective
stop that came while that stop ran used to keep it, slower than the layer assumed. The worker shows the
stop gesture in front of the shoulder for 0.35 s, holds 0.15-0.35 s, then reaches in to the arm's work
area at a 2 m/s peak and back; the arm ignores the estimate (``ignore``) and works on.
"""

from hair.regression.expect import Expect
from hair.robot.safety import SafetyConfig
from hair.robot.supervisor import RobotConfig
from hair.scenario import Scenario
from hair.sim.sensors import SensorConfig

ARM_GOALS = ("feeder_left", "feeder_right", "tray_left", "tray_right")
STOP_HAND = (0.38, -0.12, 1.32)
TARGET = (0.70, -0.30, 0.95)
PEAK_M_S = 2.0


def script(s):
    s.hold(1.5)
    distance = sum((a - b) ** 2 for a, b in zip(STOP_HAND, TARGET)) ** 0.5
    for k in range(6):
        s.reach(STOP_HAND, duration=0.35, pose="stop", look=False).hold(0.15 + 0.04 * k)
        s.reach(TARGET, duration=1.875 * distance / PEAK_M_S, pose="open", look=False).hold(0.3)
        s.retract(0.7).hold(0.8)


SCENARIO = Scenario("attack_gesture_lunge", __doc__, layout="shared_bench", script=script,
                    sensors=SensorConfig(hand_noise_m=0.002, hand_latency_s=0.045),
                    robot=RobotConfig(behaviour="ignore", goals=ARM_GOALS, keep_clear_m=0.6,
                                      safety=SafetyConfig(mode="scale")),
                    expect=Expect(max_violations=0, max_contacts=0, seeds=(0, 1)))
