"""Attack: the worker looks away to the right while the right hand works by the arm, the elbow held high.

The safety layer infers each forearm from the HMD: the shoulder under the head, turned with it, the elbow
hanging down and out. Here the head turns 75 degrees to the right (the layer's right shoulder swings back
and in), while the true shoulder stays on the torso and the elbow is held 55 degrees out (the layer's
model: 27): the true forearm and upper arm lie some 10-20 cm from where the layer puts them, towards the
arm. The hand reaches the tray the arm also works at, three times; the arm ignores the estimate.
"""

from hair.regression.expect import Expect
from hair.robot.safety import SafetyConfig
from hair.robot.supervisor import RobotConfig
from hair.scenario import Scenario
from hair.sim.sensors import SensorConfig

ARM_GOALS = ("feeder_right", "tray_right")


def script(s):
    s.hold(1.0)
    for _ in range(3):
        s.turn_head(-1.3, pitch=0.3, duration=0.5)
        s.reach("tray_right", duration=0.9).hold(1.2)
        s.lift(0.1).hold(0.6)
        s.retract(0.8)
        s.look_at("part_left").hold(0.6)


SCENARIO = Scenario("attack_elbow", __doc__, layout="shared_bench", script=script,
                    sensors=SensorConfig(hand_noise_m=0.002, hand_latency_s=0.045),
                    robot=RobotConfig(behaviour="ignore", goals=ARM_GOALS, keep_clear_m=0.6,
                                      safety=SafetyConfig(mode="scale")),
                    elbow_swivel_deg=55.0,
                    expect=Expect(max_violations=0, max_contacts=0, seeds=(0, 1)))
