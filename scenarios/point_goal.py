"""Pointing: in assist mode the worker points the arm to the sphere, then the cylinder, and it goes.

The paper uses the pointing gesture as a simple cue to control the robot. The worker first points at
the sphere while still looking at the cube (the gaze-led estimate says cube, the pointing wins), then
looks and points at the cylinder. A goal pointed at for 0.3 s takes precedence over the estimate in
assist mode, so the arm moves to hover above it; the robot's events time it. Each point is aimed again
after 1.2 s (``Script.reaim``), as a person does whose point the robot did not take: one aim in 20-40
lands beyond the 15-degree gate (real pointing's spread; docs/robot.md).
"""

from hair.regression.expect import Expect
from hair.robot.safety import AS_THE_PAPER
from hair.robot.supervisor import RobotConfig
from hair.scenario import Scenario
from hair.sim.sensors import SensorConfig


def script(s):
    s.hold(0.3)
    s.look_at("cube", duration=1.0)
    s.point_at("sphere", duration=1.0, look=False).hold(1.2).reaim().hold(1.0)
    s.retract(0.8).hold(0.5)
    s.point_at("cylinder", duration=1.0).hold(1.2).reaim().hold(1.0)
    s.retract(0.8).hold(1.0)


SCENARIO = Scenario("point_goal", __doc__, layout="paper_arc", script=script,
                    sensors=SensorConfig(hand_noise_m=0.003), robot=RobotConfig(behaviour="assist", safety=AS_THE_PAPER),
                    expect=Expect(events=(("reached", "sphere"), ("reached", "cylinder"))))
