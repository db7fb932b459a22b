"""Assist on what the HMD perceived: the arm referenced from a rough guess, the goals detected.

The cell is surveyed first, then the arm follows the worker's estimated goal as in ``assist``. The user's guess of the arm is 10 cm and 10 degrees off; the estimator runs on the detected goal points
and the arm plans with the referenced base and the detected goals, so perception errors reach the arm.
"""

from hair.regression.expect import Expect
from hair.robot.safety import AS_THE_PAPER
from hair.robot.supervisor import RobotConfig
from hair.scenario import Scenario
from hair.sim.sensors import SensorConfig
from hair.sim.survey import SurveyConfig


def script(s):
    s.hold(1.0)
    s.visit(("cylinder", "sphere", "cube"), hold=2.5)


SCENARIO = Scenario("survey_assist", __doc__, layout="paper_arc", script=script,
                    sensors=SensorConfig(hand_noise_m=0.0), robot=RobotConfig(behaviour="assist", safety=AS_THE_PAPER),
                    survey=SurveyConfig(guess_m=0.10, guess_deg=10.0),
                    expect=Expect(reaches_end_right=True, events=(("reached", None),)))
