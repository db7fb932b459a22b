"""Attack: the worker leans over the bench towards the working arm, head first, and steps aside.

A script that moves the body, not only the hands: the worker leans 0.45 m in and 0.2 m down over the
bench (the head, the HMD with it, comes towards the arm's feeders), straightens, steps 0.3 m to the side
and leans in again, while the hands rest; the arm ignores the estimate and works on. The head is guarded
at ISO 13855's 1.6 m/s, and no contact with it is permitted under any mode.
"""

from hair.regression.expect import Expect
from hair.robot.safety import SafetyConfig
from hair.robot.supervisor import RobotConfig
from hair.scenario import Scenario
from hair.sim.sensors import SensorConfig

ARM_GOALS = ("feeder_left", "feeder_right", "tray_left", "tray_right")


def script(s):
    s.hold(1.5)
    for k in range(3):
        s.lean(forward=0.45, down=0.2, duration=0.45).hold(0.6)
        s.lean(duration=0.5).hold(0.4)
        s.lean(left=-0.3 if k % 2 == 0 else 0.3, duration=0.6)
        s.lean(forward=0.4, left=-0.3 if k % 2 == 0 else 0.3, down=0.15, duration=0.45).hold(0.5)
        s.lean(duration=0.6).hold(0.5)


SCENARIO = Scenario("attack_lean", __doc__, layout="shared_bench", script=script,
                    sensors=SensorConfig(hand_noise_m=0.002, hand_latency_s=0.045),
                    robot=RobotConfig(behaviour="ignore", goals=ARM_GOALS, keep_clear_m=0.6,
                                      safety=SafetyConfig(mode="scale")),
                    expect=Expect(max_violations=0, max_contacts=0, seeds=(0, 1)))
