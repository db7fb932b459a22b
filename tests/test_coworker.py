"""The paper's robot behaviours in the workcell: yield avoids the conflicts the blind arm has, assist
follows the worker, the ghost runs ahead of the arm along the same path."""

import numpy as np
import pytest

from hair.robot.supervisor import RobotConfig
from hair.runner import run_scenario
from hair.scenario import load_scenario


@pytest.fixture(scope="module")
def runs():
    return {name: run_scenario(load_scenario(name), seed=0) for name in ("yield_random", "ignore_baseline", "assist")}


@pytest.mark.slow
def test_yield_has_no_conflicts_and_abandons_only_the_workers_goal(runs):
    robot = runs["yield_random"].summary["robot"]
    assert robot["conflicts"] == 0
    assert robot["abandoned"], "the scenario must make the arm yield at least once"
    assert all(a["goal"] == a["estimate"] for a in robot["abandoned"])


@pytest.mark.slow
def test_the_blind_baseline_conflicts_with_the_same_worker(runs):
    assert runs["ignore_baseline"].summary["robot"]["conflicts"] >= 1
    # Same worker, same seed: the same goals at the start of the random sequence.
    a = runs["ignore_baseline"].summary["robot"]["goals_chosen"]
    b = runs["yield_random"].summary["robot"]["goals_chosen"]
    assert a[:2] == b[:2]


def test_yield_stops_come_to_rest(runs):
    latencies = runs["yield_random"].summary["robot"]["stop_latency_s"]
    assert latencies and all(x is not None and x < 1.5 for x in latencies)


def test_assist_ends_above_the_workers_last_goal(runs):
    result = runs["assist"]
    last = result.summary["reaches"][-1]["goal"]
    hover = result.coworker.hover[last]
    assert np.linalg.norm(result.coworker.ticks[-1].tool - hover) < 0.01
    # Every reach gets the arm to the worker's goal; targets the estimate dropped on the way (the gaze
    # moved on first) have no latency.
    measured = [x for x in result.summary["robot"]["assist_latency_s"] if x is not None]
    assert len(measured) >= len(result.summary["reaches"])
    assert result.summary["robot"]["assist_latency_median_s"] < 2.5


def test_the_ghost_leads_the_real_arm_by_the_preview_along_the_same_path(runs):
    result = runs["yield_random"]
    cw = result.coworker
    preview = cw.config.preview_s
    t = np.array([tk.t for tk in cw.ticks])
    replans = [e.t for e in cw.supervisor.events if e.kind in ("chosen", "yielded", "stopped", "resumed")]
    compared = 0
    for i, tk in enumerate(cw.ticks):
        j = int(np.argmin(np.abs(t - (tk.t + preview))))
        if abs(t[j] - tk.t - preview) > 1e-9 or any(tk.t - 1e-9 < r <= t[j] + 1e-9 for r in replans):
            continue
        np.testing.assert_allclose(tk.ghost_q, cw.ticks[j].q_ref, atol=1e-9)
        compared += 1
    assert compared > 0.6 * len(cw.ticks)
    # The real arm tracks that reference closely (what the ghost showed is what the arm does).
    assert result.summary["robot"]["tracking_error_max_rad"] < 0.02
    assert result.summary["robot"]["tool_tracking_error_max_m"] < 0.01


def test_the_ghost_in_mujoco_sits_where_its_joint_angles_put_the_arm(runs):
    cw = runs["yield_random"].coworker
    cell = cw.cell
    # The ghost's last link (tool0 carries no mesh) against Pinocchio's tool0 for the ghost's joint angles:
    # wrist_3_link's origin lies 8.23 cm behind tool0 along the tool's y axis.
    wrist = cell.data.mocap_pos[cell.model.body_mocapid[cell.id("body", "ghost/wrist_3_link")]]
    pose = cw.kinematics.tool_pose(cw.ticks[-1].ghost_q)
    assert np.linalg.norm(wrist - pose.translation) == pytest.approx(0.0823, abs=1e-6)


def test_the_hologram_marks_the_arms_goal(runs):
    ticks = runs["yield_random"].coworker.ticks
    with_goal = [tk for tk in ticks if tk.goal is not None and tk.hologram is not None]
    assert with_goal
    assert all(np.allclose(tk.hologram, runs["yield_random"].coworker.hover[tk.goal]) for tk in with_goal)
    assert all(tk.cue is not None and tk.cue.distance > 0 for tk in with_goal)


def test_stop_and_resume_on_the_supervisor(runs):
    from hair.coworker import Coworker
    from hair.sim.layout import load_layout
    from hair.sim.workcell import Workcell
    from hair.types import Estimate

    cell = Workcell(load_layout("paper_arc"))
    cw = Coworker(cell, RobotConfig(behaviour="ignore", preview_s=0.0), np.random.default_rng(0))
    unknown = Estimate(0.0, np.array([0, 0, 0, 1.0, 0]), ("cylinder", "cube", "sphere"), "unknown", True, np.zeros(3))
    dt = 0.001
    for k in range(60):  # one second at 60 Hz: the arm is on its way
        cw.decide(k / 60, unknown)
        cw.drive(k / 60, 17, dt)
    moving = np.abs(cw.schedule.state(1.0).dq).max()
    assert moving > 0.1
    cw.supervisor.stop(1.0, "stop gesture")
    end = cw.schedule.end_time()
    assert np.abs(cw.schedule.state(end).dq).max() < 1e-9 and end - 1.0 < 1.0
    for k in range(60, 150):
        cw.decide(k / 60, unknown)  # stopped: no new motion while stopped
    assert cw.schedule.end_time() == end
    cw.supervisor.resume(2.5)
    assert cw.schedule.end_time() > 2.5
    kinds = [e.kind for e in cw.supervisor.events]
    assert "stopped" in kinds and "resumed" in kinds


def test_bad_robot_settings_are_rejected():
    from hair.errors import InvalidInputError

    with pytest.raises(InvalidInputError, match="behaviour must be one of"):
        RobotConfig(behaviour="dance")
    with pytest.raises(InvalidInputError, match="preview_s"):
        RobotConfig(preview_s=-1)


@pytest.mark.slow
def test_yield_keeps_away_from_a_goal_a_hand_is_at_whatever_the_estimate_says():
    """The hand rests on the sphere, the estimate says unknown: the arm never picks the sphere while the
    hand is there (avoid_hands), and does once it is gone or the rule is off."""
    from hair.coworker import Coworker
    from hair.errors import InvalidInputError
    from hair.sim.layout import load_layout
    from hair.sim.workcell import Workcell
    from hair.types import Estimate

    layout = load_layout("paper_arc")
    sphere = np.array(layout.object("sphere").grasp_point)
    unknown = Estimate(0.0, np.array([0, 0, 0, 1.0, 0]), ("cylinder", "cube", "sphere"), "unknown", True, np.zeros(3))

    def chosen(avoid: bool, seed: int) -> list[str]:
        cw = Coworker(Workcell(layout, ghost=False), RobotConfig(behaviour="yield", dwell_s=0.0, preview_s=0.0,
                                                                 avoid_hands=avoid), np.random.default_rng(seed))
        for k in range(600):  # ten seconds, the hand on the sphere (and the left hand lost)
            cw.decide(k / 60, unknown._replace(t=k / 60), hands={"right": sphere, "left": None})
            cw.drive(k / 60, 17, 0.001)
        return [e.goal for e in cw.supervisor.events if e.kind == "chosen"]

    picks = [chosen(True, seed) for seed in range(3)]
    assert all(len(p) >= 3 and "sphere" not in p for p in picks)
    assert any("sphere" in chosen(False, seed) for seed in range(3))
    cw = Coworker(Workcell(layout, ghost=False), RobotConfig(behaviour="yield"), np.random.default_rng(0))
    with pytest.raises(InvalidInputError, match=r"occupied goal\(s\) \['box'\] are not among"):
        cw.supervisor.tick(0.0, unknown, None, ["box"])
    with pytest.raises(InvalidInputError, match="avoid_hands must be True or False"):
        RobotConfig(avoid_hands=1)
