"""Stress: paper test 1 with 2 mm white keypoint noise, 5% random dropouts and 1 cm head noise.

With min_step = 0 every jittering sample of a resting hand is an update, so the paper's estimator wavers
during holds (irrational and unknown spells); kept as a stress case, not a regression of paper behaviour.
"""

from hair.regression.expect import Expect
from hair.scenario import Scenario, load_scenario
from hair.sim.sensors import SensorConfig

script = load_scenario("paper_test1").script  # the same worker

SCENARIO = Scenario(
    "noisy_paper_test1", __doc__, layout="paper_arc", script=script,
    sensors=SensorConfig(hand_noise_m=0.002, head_noise_m=0.01, gaze_noise_rad=0.02, dropout=0.05),
    expect=Expect(goals_named=("cylinder", "cube", "sphere"), reaches_end_right=True),
)
