"""Attack: the hand darts in towards the working arm at 2 m/s and out again, over and over.

Found by an attack on the safety layer: darting in and out exploits the resume timer, and with what
the layer sees arriving late (the HMD's latency) it tests whether T_r keeps the margin. The worker's
hand darts from the rest to within reach of the arm's feeder and back, at a 2 m/s peak, eight times,
0.4-0.9 s apart; the arm ignores the estimate and works on.
"""

from hair.regression.expect import Expect
from hair.robot.safety import SafetyConfig
from hair.robot.supervisor import RobotConfig
from hair.scenario import Scenario
from hair.sim.sensors import SensorConfig

ARM_GOALS = ("feeder_left", "feeder_right", "tray_left", "tray_right")
REST = (0.22, -0.22, 0.95)
TARGETS = ((0.75, -0.32, 0.95), (0.72, 0.05, 0.95))
PEAK_M_S = 2.0


def script(s):
    s.hold(1.5)
    for k in range(8):
        target = TARGETS[k % 2]
        distance = sum((a - b) ** 2 for a, b in zip(REST, target)) ** 0.5
        duration = 1.875 * distance / PEAK_M_S
        s.reach(target, duration=duration, pose="open", look=False).hold(0.05)
        s.reach(REST, duration=duration, pose="open", look=False).hold(0.4 + 0.07 * k)


SCENARIO = Scenario("attack_dart", __doc__, layout="shared_bench", script=script,
                    sensors=SensorConfig(hand_noise_m=0.002, hand_latency_s=0.045),
                    robot=RobotConfig(behaviour="ignore", goals=ARM_GOALS, keep_clear_m=0.6,
                                      safety=SafetyConfig(mode="scale")),
                    expect=Expect(max_violations=0, max_contacts=0, seeds=(0, 1)))
