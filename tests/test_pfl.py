"""Power and force limiting (ISO/TS 15066 Annex A) and the layer's ``hybrid`` mode; the judge's contacts."""

import numpy as np
import pytest
from helpers import MOUNT
from helpers import SAFETY_FORWARD as FORWARD
from helpers import hand_keypoints as _hand
from helpers import moving_arm as _moving

from hair.robot.capsules import ArmCapsules
from hair.robot.judge import SafetyJudge
from hair.robot.pfl import HAND, HEAD, LOWER_ARM, REGIONS, effective_mass, point_regions
from hair.robot.planning import JointLimits, JointState, plan_move
from hair.robot.safety import SafetyConfig, SafetyLayer
from hair.robot.ur5 import HOME_QPOS

HOME = np.array(HOME_QPOS)


def test_the_permissible_speed_is_the_transient_force_over_the_root_of_reduced_mass_times_stiffness():
    robot = effective_mass(ArmCapsules().model)
    assert robot == pytest.approx(0.5 * (3.7 + 8.393 + 2.275 + 1.219 + 1.219 + 0.188), abs=1e-3)  # M / 2, no payload
    mu = 1 / (1 / 0.6 + 1 / robot)
    assert HAND.permissible_speed(robot) == pytest.approx(280.0 / np.sqrt(mu * 75e3))
    # At that speed a contact transfers the energy the force limit allows: F^2 / (2 k) (A.3.2).
    assert HAND.energy(HAND.permissible_speed(robot), robot) == pytest.approx(280.0**2 / (2 * 75e3))
    assert HEAD.permissible_speed(robot) == 0.0
    assert 1.0 < LOWER_ARM.permissible_speed(robot) < HAND.permissible_speed(robot) < 1.5
    assert LOWER_ARM.permissible_speed(robot + 5.0) < LOWER_ARM.permissible_speed(robot)  # a payload lowers it


def test_each_body_point_has_its_region():
    part = np.array([0] + [1] * 28 + [2] * 28)
    regions = [REGIONS[k].name for k in point_regions(part)]
    assert regions[0] == "head"
    for start in (1, 29):
        assert regions[start:start + 21] == ["hand"] * 21 and regions[start + 21:start + 28] == ["lower arm"] * 7
    # the judge's blocks carry the rig's upper arm after the forearm; an answer is shared, so read-only
    judged = point_regions(np.array([0] + [2] * 31 + [1] * 30))
    assert [REGIONS[k].name for k in judged[1:32]] == ["hand"] * 21 + ["lower arm"] * 7 + ["upper arm"] * 3
    assert [REGIONS[k].name for k in judged[32:]] == ["hand"] * 21 + ["lower arm"] * 7 + ["upper arm"] * 2
    assert point_regions(np.array([0] + [2] * 31 + [1] * 30)) is judged and not judged.flags.writeable


def _hybrid(**cfg) -> SafetyLayer:
    return SafetyLayer(SafetyConfig(mode="hybrid", **cfg), JointLimits(), 60.0, MOUNT, hands=("right",))


def test_hybrid_caps_the_arm_at_the_hand_s_permissible_speed_where_ssm_would_stop_it():
    state, nxt = _moving()
    hand = _hand(0.6, -0.3, 0.95)
    stop = SafetyLayer(SafetyConfig(mode="scale"), JointLimits(), 60.0, MOUNT, hands=("right",))
    layer = _hybrid()
    body_far = layer.body(0.0, np.array([-0.3, 0.0, 1.55]), FORWARD, {"right": hand})
    assert stop.update(0.0, state, nxt, *body_far).action == "stop"  # SSM: inside S_p
    tick = layer.update(0.0, state, nxt, *body_far)
    assert tick.separation.margin < 0 and not tick.stopped
    (d, v_r, sp, _arm, _i), _body = layer._last
    inside = d - sp < 0
    cap = layer.contact.speed[point_regions(_body.part)[inside]]
    assert np.all(v_r[inside] * tick.scale <= cap + 1e-9)  # the arm's speed towards each inside point


def test_hybrid_stops_for_the_head_and_for_a_hand_the_arm_could_clamp_on_the_table():
    state, nxt = _moving()
    layer = _hybrid()
    tick = layer.update(0.0, state, nxt, *layer.body(0.0, np.array([0.55, -0.2, 1.2]), FORWARD,
                                                      {"right": _hand(-0.2, -0.3, 0.95)}))
    assert tick.action == "stop" and "head" in tick.reason
    # The arm moving down onto a hand flat on the table (the arm stands on it at z = 0.75).
    down = plan_move(JointState.at_rest(HOME), HOME + [0.0, 0.9, -0.6, 0.0, 0.0, 0.0], JointLimits())
    layer = _hybrid()
    for k in range(1, 40):
        t = k * down.duration / 40
        state, nxt = down.at(t), down.at(t + 1 / 60).q
        tip = layer.capsules.ends(state.q)[1][-1]
        tick = layer.update(t, state, nxt, *layer.body(t, np.array([-0.3, 0.0, 1.55]), FORWARD,
                                                      {"right": _hand(tip[0], tip[1], 0.78)}))
        if tick.stopped:
            break
    assert tick.action == "stop" and "clamp" in tick.reason


def test_a_clamp_is_closing_one_period_ahead_and_at_any_approach_for_the_layer_from_1_mm_s_for_the_judge():
    """The judge reads a sample before the layer has acted on it: a rule that flipped at the same sample for
    both was one sample late (3 samples in 135 runs). The layer's closing test runs one period further and
    counts any approach; the judge's counts an approach from 1 mm/s."""
    from hair.robot.pfl import JUDGED_APPROACH_M_S
    from hair.robot.worker import BodyPoints

    limits = _hybrid().contact
    body = BodyPoints(np.array([[0.5, 0.0, 0.78]]), np.array([0.01]), np.array([1]))  # a hand point on the table
    arm, sp = np.array([[0.5, 0.0, 0.9]]), np.array([0.5])  # the arm above it, the point inside S_p

    def forbid(d, v_r, reaction, approach=0.0):
        return limits.assess(np.array([d]), np.array([v_r]), sp, arm, body, 1.0, reaction, 0.1, 0.1, approach)[0]

    assert "clamp" in forbid(0.1, 0.0005, 0.1) and not forbid(0.1, 0.0005, 0.1, JUDGED_APPROACH_M_S)
    # 0.13 m away at 0.1 m/s: closes within T_r + T_s (0.2 s) + C only with the period (1/60 s) added
    assert not forbid(0.121, 0.1, 0.1) and "clamp" in forbid(0.121, 0.1, 0.1 + 1 / 60)
    layer, seen = _hybrid(), []
    assess = layer.contact.assess
    layer.contact.assess = lambda *a, **k: seen.append(a[6:]) or assess(*a, **k)
    state, nxt = _moving()
    layer.update(0.0, state, nxt, *layer.body(0.0, np.array([-0.3, 0.0, 1.55]), FORWARD, {"right": _hand(0.5, 0.0, 0.8)}))
    assert seen and seen[0][0] == pytest.approx(layer.reaction + layer.period) and len(seen[0]) == 3  # any approach


def test_a_moving_arm_touching_a_forearm_on_the_table_is_closing_whatever_its_approach():
    """attack_elbow: an arm setting off beside a forearm resting on the table moves along it first (no
    approach a look-ahead of one period sees) and turns towards it a sample later; the layer counts a
    point nearer than C as closing while the arm moves (it passes ``touching_m`` then)."""
    from hair.robot.worker import BodyPoints

    limits = _hybrid().contact
    body = BodyPoints(np.array([[0.5, 0.0, 0.78]]), np.array([0.01]), np.array([2]))
    arm, sp = np.array([[0.5, 0.0, 0.9]]), np.array([0.5])

    def forbid(d, touching):
        return limits.assess(np.array([d]), np.array([0.0]), sp, arm, body, 1.0, 0.1, 0.1, 0.05, touching_m=touching)[0]

    assert not forbid(0.01, 0.0) and "clamp" in forbid(0.01, 0.05) and not forbid(0.06, 0.05)


@pytest.mark.slow
def test_the_attack_on_the_elbow_breaks_no_margin_under_hybrid():
    """The worker looks away with the elbow held high, the forearm resting by the tray the arm works at:
    before the touching rule the arm set off along the forearm and the judge found it closing (1 violation)."""
    from hair.runner import run_scenario
    from hair.scenario import load_scenario

    s = run_scenario(load_scenario("attack_elbow"), seed=0, record=False, safety="hybrid").summary["safety"]
    assert s["violations"] == 0 and s["contacts_arm_moving"] == 0 and s["protective_stops"] > 0


@pytest.mark.slow
def test_a_hand_coming_down_on_the_table_is_clamped_nowhere_though_the_layer_sees_it_late():
    """attack_elbow, seed 6: the hand comes down by the tray at 0.7 m/s while the arm sets off; the layer
    sees it 45 ms late, and without an allowance for that it found the arm closing a sample after the
    judge did (2 violations; 7 of seeds 0-19). The clamp test now takes the hand as up to
    ``clamp_hand_speed_m_s`` x ``latency_s`` nearer than seen."""
    import dataclasses

    from hair.runner import run_scenario
    from hair.scenario import load_scenario

    scenario = load_scenario("attack_elbow")
    judged = {}
    for speed in (1e-3, SafetyConfig().clamp_hand_speed_m_s):  # as good as no allowance, and the default
        safety = dataclasses.replace(scenario.robot.safety, mode="hybrid", clamp_hand_speed_m_s=speed)
        cell = dataclasses.replace(scenario, robot=dataclasses.replace(scenario.robot, safety=safety))
        judged[speed] = run_scenario(cell, seed=6, record=False).summary["safety"]["violations"]
    assert judged[1e-3] > 0 and judged[SafetyConfig().clamp_hand_speed_m_s] == 0


def test_hybrid_lets_a_parked_arm_rest_beside_a_hand():
    layer = _hybrid()
    rest = JointState.at_rest(HOME)
    tip = layer.capsules.ends(HOME)[1][-1]
    tick = layer.update(0.0, rest, HOME, *layer.body(0.0, np.array([-0.3, 0.0, 1.55]), FORWARD,
                                                     {"right": _hand(tip[0], tip[1] - 0.08, tip[2])}))
    assert not tick.stopped and tick.action is None


def test_the_judge_tells_contacts_with_a_moving_arm_from_a_hand_laid_on_a_parked_one():
    judge = SafetyJudge(SafetyConfig(mode="hybrid"), JointLimits(), 60.0, MOUNT, ("right",))
    state, nxt = _moving()
    tip = judge.twin.capsules.ends(state.q)[1][-1]
    hands = {"right": _hand(tip[0], tip[1], tip[2])}
    judge.judge(0.0, np.array([-0.3, 0.0, 1.55]), FORWARD, hands, state.q, state.dq, state, nxt, False)
    hit = judge.contact(0.0, moving=True)
    assert hit.region in ("hand", "lower arm") and hit.moving and hit.energy_j >= 0
    judge.judge(1.0, np.array([-0.3, 0.0, 1.55]), FORWARD, hands, state.q, np.zeros(6),
                JointState.at_rest(state.q), state.q, False)
    rest = judge.contact(1.0, moving=False)
    assert rest.speed_m_s == 0.0 and not rest.moving
    s = judge.summary()
    assert s["contacts"] == 2 and s["contacts_arm_moving"] == 1
    assert s["contacts_above_permissible"] == int(hit.speed_m_s > hit.permissible_m_s)
    assert s["head_contacts"] == 0 and s["violations"] == judge.violations()


def test_a_head_on_a_link_is_a_head_contact_of_the_judge():
    judge = SafetyJudge(SafetyConfig(mode="scale"), JointLimits(), 60.0, MOUNT, ("right",))
    state, nxt = _moving()
    a, b = judge.twin.capsules.ends(state.q)
    on_link = 0.5 * (a[2] + b[2])  # the middle of a link: the head's centre there
    head = on_link - np.array([-0.09, 0.0, 0.0])  # the HMD sits 9 cm in front of the skull's centre
    judge.judge(0.0, head, np.array([1.0, 0.0, 0.0]), {"right": _hand(-0.3, -0.3, 0.9)}, state.q, state.dq, state,
                nxt, False)
    s = judge.summary()
    assert s["head_contacts"] == 1 and s["contacts_arm_moving"] == 1 and s["violations"] == 1


def test_the_judge_sees_the_arm_touch_the_rigs_own_torso_and_head():
    """The torso, shoulders, neck and head are the rig's own geometry (posed by the script, not by the
    layer's body model): an arm link through them is a contact of the chest or the head region."""
    from hair.sim.layout import load_layout
    from hair.sim.script import Script
    from hair.sim.workcell import Workcell

    cell = Workcell(load_layout("paper_arc"), ghost=False)
    state = Script(load_layout("paper_arc")).hold(0.5).build().state(0.0)
    cell.pose_human(state, forward=True)
    assert cell.body_contacts() == []  # the worker at the table, the arm at home
    tool = cell.tool_position()
    for shift, region in (([0.0, 0.0, 0.0], "chest"), ([0.0, 0.0, -0.35], "head")):
        # the worker moved so that the torso (or, lower, the head) is where the tool is
        at = state.body_pos + (tool - (state.body_pos + [-0.05, 0.0, 1.16])) + shift
        moved = state._replace(body_pos=at, head_pos=state.head_pos + (at - state.body_pos))
        cell.pose_human(moved, forward=True)
        hits = cell.body_contacts()
        assert region in {r for r, _ in hits} and all(speed >= 0.0 for _, speed in hits)
    judge = SafetyJudge(SafetyConfig(mode="scale"), JointLimits(), 60.0, np.eye(4), ("right",))
    hit = judge.body_contact(1.0, "chest", 0.9, moving=True)
    assert hit.region == "chest" and hit.speed_m_s == 0.9 and hit.permissible_m_s == pytest.approx(
        REGIONS[4].permissible_speed(judge.twin.contact.robot_kg))
    assert judge.body_contact(1.0, "chest", 0.9, moving=True) is None  # one per region and sample
