"""The safety layer: ISO/TS 15066's protective distance, the Ruckig stop, lost hands, the modes, and the
measures a run reports; the layer alone, without MuJoCo, and in the closed loop."""

import dataclasses
import itertools
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from hair.errors import InvalidInputError
from hair.robot.planning import JointLimits, JointState, plan_stop
from hair.robot.safety import SafetyConfig, SafetyLayer
from hair.robot.ur5 import HOME_QPOS
from hair.robot.worker import FOREARM_M, UPPER_ARM_M, elbow, shoulder

HOME = np.array(HOME_QPOS)


def _layer(**cfg) -> SafetyLayer:
    return SafetyLayer(SafetyConfig(**cfg), JointLimits(), 60.0, MOUNT, hands=("right",))


def test_the_protective_distance_of_an_arm_at_rest_is_v_h_t_r_plus_the_constants():
    layer = _layer()
    body, speed = layer.body(0.0, HEAD, FORWARD, {"right": _hand(0.6)})
    sep = layer.separation(JointState.at_rest(HOME), HOME, body, speed)
    t_r = 0.10 + 1 / 60 + 0.045  # controller, HMD period, HMD latency
    assert layer.reaction == pytest.approx(t_r)
    assert sep.stop_time == 0.0 and sep.stop_distance == 0.0 and sep.v_r == 0.0
    assert sep.protective == pytest.approx(2.0 * t_r + 0.02 + 0.02 + 0.01)  # v_h T_r + C + Z_d + Z_r
    assert sep.margin == pytest.approx(sep.d - sep.protective)


def _approach(layer, t_s: float = 0.0, v: float = 2.0) -> float:
    """The worker's approach term over T_r less the latency, and T_s, with ISO 13855's rule, plus the
    latency at full speed (a position that old may be that far off)."""
    t = layer.reaction - layer.config.latency_s + t_s
    approach = v * t if v * t <= 0.5 else max(1.6 * t, 0.5)
    return approach + v * layer.config.latency_s


def test_above_half_a_metre_iso_13855_lets_the_body_speed_stand_for_the_hands():
    slow = _layer(reaction_s=0.3)  # 2.0 m/s x 0.32 s = 0.63 m > 0.5 m: 1.6 m/s
    body, speed = slow.body(0.0, HEAD, FORWARD, {"right": _hand(0.6)})
    sep = slow.separation(JointState.at_rest(HOME), HOME, body, speed)
    t = slow.reaction - slow.config.latency_s
    assert sep.protective == pytest.approx(1.6 * t + 2.0 * slow.config.latency_s + 0.05)
    assert sep.protective == pytest.approx(_approach(slow) + 0.05)


def test_the_half_metre_floor_holds_the_approach_term_only_and_every_other_term_adds():
    """The floor of ISO 13855's rule is on the worker's approach v_h (T_r + T_s): held at 0.5 m, it used to
    swallow the constants and T_r's latency (an attack darting at 2 m/s broke the margin there). The
    latency counts at the hand's full speed, outside the rule."""
    layer = _layer(reaction_s=0.26)  # 2.0 x 0.277 s > 0.5 m > 1.6 x 0.277 s: the approach term is the floor
    body, speed = layer.body(0.0, HEAD, FORWARD, {"right": _hand(0.6)})
    sep = layer.separation(JointState.at_rest(HOME), HOME, body, speed)
    assert sep.protective == pytest.approx(0.5 + 2.0 * 0.045 + 0.05)  # the floor, the latency, C + Z_d + Z_r
    later = _layer(reaction_s=0.26, latency_s=0.06)
    sep_later = later.separation(JointState.at_rest(HOME), HOME, *later.body(0.0, HEAD, FORWARD, {"right": _hand(0.6)}))
    assert sep_later.protective == pytest.approx(sep.protective + 2.0 * 0.015)  # 15 ms more: 3 cm more
    judged = layer.separation(JointState.at_rest(HOME), HOME, body, speed, reaction=layer.reaction - 0.045)
    assert judged.protective == pytest.approx(0.5 + 0.05)  # true poses (the judge's) are not late


def test_a_moving_arm_adds_its_speed_its_stop_and_the_workers_speed_over_the_stop():
    layer = _layer()
    state, nxt = _moving()
    body, speed = layer.body(0.0, HEAD, FORWARD, {"right": _hand(0.75, -0.2, 0.95)})
    sep = layer.separation(state, nxt, body, speed)
    assert sep.exact and sep.stop_time > 0 and sep.stop_distance > 0
    expected = _approach(layer, sep.stop_time) + sep.v_r * layer.reaction + sep.stop_distance + 0.05
    assert sep.protective == pytest.approx(expected)
    at_rest = layer.separation(JointState.at_rest(state.q), state.q, body, speed)
    assert sep.protective > at_rest.protective + 0.1


def test_the_stopping_time_and_distance_are_the_ruckig_stop_replayed():
    layer = _layer()
    state, nxt = _moving()
    body, speed = layer.body(0.0, HEAD, FORWARD, {"right": _hand(0.75, -0.2, 0.95)})
    sep = layer.separation(state, nxt, body, speed)
    stop = plan_stop(state, layer.stop_limits)
    assert sep.stop_time == pytest.approx(stop.duration)
    # The longest path any capsule end travels over the stop, replayed finely.
    ends = [np.concatenate(layer.capsules.ends(stop.at(t).q)) for t in np.linspace(0.0, stop.duration, 200)]
    path = sum(np.linalg.norm(b - a, axis=1) for a, b in itertools.pairwise(ends)).max()
    assert path * 0.99 <= sep.stop_distance <= path * 1.01


def test_the_cheap_bounds_never_undercut_the_exact_terms():
    layer = _layer()
    state, nxt = _moving()
    for x in (0.3, 0.45, 0.6, 0.75):
        body, speed = layer.body(0.0, HEAD, FORWARD, {"right": _hand(x, -0.2, 0.95)})
        sep = layer.separation(state, nxt, body, speed)
        if not sep.exact:  # the bounds showed the margin holds: the exact margin must hold too
            exact = layer.separation(state, nxt, body, speed, reaction=layer.reaction)
            assert exact.margin >= 0.0 or not exact.exact


def test_a_hand_that_disappears_makes_the_layer_more_cautious_never_less():
    layer = _layer()
    state, nxt = _moving()
    hand_at = _hand(0.1, -0.3, 1.0)  # within the arm's reach of the shoulder
    seen = layer.separation(state, nxt, *layer.body(0.0, HEAD, FORWARD, {"right": hand_at}))
    times = (0.0, 0.05, 0.2, 0.5, 2.0)
    lost = [layer.separation(state, nxt, *layer.body(t, HEAD, FORWARD, {"right": None})) for t in times]
    assert lost[0].margin == pytest.approx(seen.margin)
    assert all(sep.margin <= seen.margin + 1e-12 for sep in lost)
    # Growing by v_h t while that stays within the arm's reach; then capped at the reach about the shoulder.
    assert [sep.d for sep in lost[:4]] == pytest.approx([seen.d - 2.0 * t for t in times[:4]])
    body, _speed = layer.body(2.0, HEAD, FORWARD, {"right": None})
    hand = body.part == 1
    assert hand.sum() == 1 and body.radius[hand][0] >= UPPER_ARM_M + FOREARM_M
    assert np.linalg.norm(hand_at - body.points[hand][0], axis=1).max() < body.radius[hand][0]
    # Seen beyond the body model's reach (a longer arm than the model's): it keeps growing, no cap.
    odd = _layer()
    odd.body(0.0, HEAD, FORWARD, {"right": _hand(0.6)})
    body, _speed = odd.body(2.0, HEAD, FORWARD, {"right": None})
    assert (body.part == 1).sum() > 1 and body.radius[body.part == 1].min() >= 4.0
    # Never seen: anywhere an arm's length from its shoulder.
    fresh = _layer()
    body, _speed = fresh.body(0.0, HEAD, FORWARD, {"right": None})
    assert body.radius.max() >= UPPER_ARM_M + FOREARM_M


def test_the_elbow_sits_an_upper_arm_from_the_shoulder_and_a_forearm_from_the_wrist():
    s = shoulder(HEAD, FORWARD, "right")
    assert s[1] < HEAD[1] and s[2] < HEAD[2]  # right and below the HMD
    for wrist in (s + [0.3, -0.1, -0.2], s + [0.2, 0.1, -0.3], s + [0.35, -0.2, 0.1]):
        assert np.linalg.norm(np.subtract(wrist, s)) < UPPER_ARM_M + FOREARM_M
        e = elbow(s, wrist, "right")
        assert np.linalg.norm(e - s) == pytest.approx(UPPER_ARM_M)
        assert np.linalg.norm(e - wrist) == pytest.approx(FOREARM_M)
        assert e[2] < max(s[2], wrist[2])  # hangs down
    far = elbow(s, s + [2.0, 0.0, 0.0], "right")  # out of reach: on the line
    assert np.allclose(far, s + [UPPER_ARM_M, 0.0, 0.0])


def test_the_worker_is_posed_by_the_python_form_of_the_layers_compiled_arm_model_to_the_last_bit():
    """The simulator poses the forearm with shoulder() and elbow() (no numba loaded for a run without an
    arm); the layer guards it with the compiled _shoulder and _elbow. One source, run both ways: equal."""
    from hair.robot import worker

    rng = np.random.default_rng(0)
    for _ in range(200):
        head, forward = rng.normal([0, 0, 1.5], 0.3), rng.normal(0, 1, 3)
        wrist = head + rng.normal([0.3, 0, -0.4], 0.3)
        for side, left in (("right", False), ("left", True)):
            s = shoulder(head, forward, side)
            assert np.array_equal(s, worker._shoulder(head, forward, left))
            assert np.array_equal(elbow(s, wrist, side), worker._elbow(s, wrist, left))


def test_stop_mode_stops_below_the_margin_and_resumes_after_the_release_time():
    layer = _layer(mode="stop", release_s=0.5)
    state, nxt = _moving()
    far = layer.body(0.0, HEAD, FORWARD, {"right": _hand(-0.1, -0.3, 0.95)})
    near = layer.body(0.0, HEAD, FORWARD, {"right": _hand(0.6, -0.3, 0.95)})
    assert layer.separation(state, nxt, *far).margin > 0 > layer.separation(state, nxt, *near).margin
    assert layer.update(0.0, state, nxt, *far).action is None
    tick = layer.update(0.1, state, nxt, *near)
    assert tick.action == "stop" and tick.stopped and "protective stop" in tick.reason
    rest = JointState.at_rest(state.q)
    actions = [layer.update(0.2 + k / 60, rest, rest.q, *far).action for k in range(40)]
    first = actions.index("resume")
    assert (first + 1) / 60 >= 0.5 - 1e-9 and actions.count("resume") == 1


def test_scale_mode_slows_the_arm_before_it_has_to_stop():
    layer = _layer(mode="scale")
    state, nxt = _moving()
    scales = []
    for x in (-0.3, 0.1, 0.3):  # the hand comes nearer: full speed, slower, stopped
        tick = layer.update(0.0, state, nxt, *layer.body(0.0, HEAD, FORWARD, {"right": _hand(x, -0.3, 0.95)}))
        scales.append(tick.scale)
        if tick.stopped:
            break
    assert scales[0] == 1.0 and 0.1 <= min(scales) < 1.0 and tick.stopped


def test_off_mode_measures_and_never_acts():
    layer = _layer(mode="off")
    state, nxt = _moving()
    tick = layer.update(0.0, state, nxt, *layer.body(0.0, HEAD, FORWARD, {"right": _hand(0.9, -0.2, 0.95)}))
    assert tick.separation.margin < 0 and tick.action is None and not tick.stopped


@pytest.mark.parametrize("field, value", [("mode", "fast"), ("reaction_s", -0.1), ("latency_s", math.nan),
                                          ("hand_speed_m_s", math.inf), ("release_s", -1.0), ("min_scale", 0.0),
                                          ("stop_acceleration", 0.0), ("decel_m_s2", -2.0), ("tracking_m", True)])
def test_bad_parameters_are_refused_naming_the_parameter(field, value):
    with pytest.raises(InvalidInputError, match=field):
        SafetyConfig(**{field: value})


def test_bad_worker_input_is_refused_naming_the_field():
    layer = _layer()
    with pytest.raises(InvalidInputError, match="HMD pose"):
        layer.body(0.0, [np.nan, 0, 1.5], FORWARD, {"right": _hand(0.5)})
    with pytest.raises(InvalidInputError, match="right hand's keypoints"):
        layer.body(0.0, HEAD, FORWARD, {"right": np.zeros((20, 3))})
    with pytest.raises(InvalidInputError, match="hands"):
        SafetyLayer(SafetyConfig(), JointLimits(), 60.0, MOUNT, hands=("middle",))


# -- in the closed loop ------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def lunge():
    from hair.runner import run_scenario
    from hair.scenario import load_scenario

    return {mode: run_scenario(load_scenario("ssm_lunge"), seed=0, record=False, safety=mode)
            for mode in ("off", "stop", "scale")}


@pytest.mark.slow
def test_the_lunge_touches_an_unguarded_arm_and_never_a_guarded_one(lunge):
    off = lunge["off"].summary["safety"]
    assert off["violations"] > 0 and off["least_true_margin_m"] < 0
    for mode in ("stop", "scale"):
        s = lunge[mode].summary["safety"]
        assert s["mode"] == mode and s["violations"] == 0 and s["contacts"] == 0
        assert s["protective_stops"] >= 1


@pytest.mark.slow
def test_scale_keeps_the_margin_while_the_arm_moves_through_the_lunge(lunge):
    cw = lunge["scale"].coworker
    moving = [tk for tk in cw.safety_ticks if not tk.stopped]
    assert moving and all(tk.separation.margin >= 0 for tk in moving if tk.action != "stop")
    assert any(tk.scale < 1.0 for tk in cw.safety_ticks)
    assert lunge["scale"].summary["safety"]["time_slowed_s"] > 0


@pytest.mark.slow
def test_the_unguarded_arm_meets_the_worker_in_mujoco():
    from hair.runner import run_scenario
    from hair.scenario import load_scenario

    s = run_scenario(load_scenario("ssm_shared_goal"), seed=0, record=False, safety="off",).summary["safety"]
    ignore = dataclasses.replace(load_scenario("ssm_shared_goal"))
    ignore = dataclasses.replace(ignore, robot=dataclasses.replace(ignore.robot, behaviour="ignore"))
    blind = run_scenario(ignore, seed=0, record=False, safety="off").summary["safety"]
    assert blind["contacts"] >= 1 and blind["least_separation_m"] < 0
    assert s["violations"] > 0


@pytest.mark.slow
def test_the_layer_makes_the_same_decisions_from_recorded_states_without_mujoco(lunge, tmp_path):
    from hair.runner import run_scenario
    from hair.scenario import load_scenario

    recorded = []
    original = SafetyLayer.update

    def spy(self, t, state, next_q, body, speed):
        tick = original(self, t, state, next_q, body, speed)
        if self.config.mode != "off":
            recorded.append((t, state, next_q, tick.action))
        return tick

    inputs = []
    original_body = SafetyLayer.body

    def spy_body(self, t, head, forward, hands):
        if self.config.mode != "off":
            inputs.append((t, np.asarray(head), np.asarray(forward), hands.get("right")))
        return original_body(self, t, head, forward, hands)

    SafetyLayer.update, SafetyLayer.body = spy, spy_body
    try:
        result = run_scenario(load_scenario("ssm_lunge"), seed=0, record=False, safety="stop")
    finally:
        SafetyLayer.update, SafetyLayer.body = original, original_body
    assert len(recorded) == len(inputs) and any(a == "stop" for *_x, a in recorded)
    np.savez(tmp_path / "states.npz", t=[r[0] for r in recorded], q=[r[1].q for r in recorded],
             dq=[r[1].dq for r in recorded], ddq=[r[1].ddq for r in recorded], next_q=[r[2] for r in recorded],
             head=[i[1] for i in inputs], forward=[i[2] for i in inputs],
             seen=[i[3] is not None for i in inputs],
             keypoints=[np.zeros((21, 3)) if i[3] is None else i[3] for i in inputs])
    mount = np.eye(4)
    mount[:3, :3], mount[:3, 3] = result.coworker.cell.mount_rot, result.coworker.cell.mount_pos
    np.save(tmp_path / "mount.npy", mount)
    replay = f"""
import json, sys
import numpy as np
from hair.robot.planning import JointLimits, JointState
from hair.robot.safety import SafetyConfig, SafetyLayer
d = np.load({str(tmp_path / 'states.npz')!r})
layer = SafetyLayer(SafetyConfig(mode="stop"), JointLimits(), 60.0, np.load({str(tmp_path / 'mount.npy')!r}), ("right",))
actions = []
for k in range(len(d["t"])):
    kp = d["keypoints"][k] if d["seen"][k] else None
    body, speed = layer.body(float(d["t"][k]), d["head"][k], d["forward"][k], {{"right": kp}})
    state = JointState(d["q"][k], d["dq"][k], d["ddq"][k])
    actions.append(layer.update(float(d["t"][k]), state, d["next_q"][k], body, speed).action)
assert "mujoco" not in sys.modules, "the safety layer imported MuJoCo"
print(json.dumps(actions))
"""
    out = subprocess.run([sys.executable, "-c", replay], check=False, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout) == [a for *_x, a in recorded]
from helpers import MOUNT
from helpers import SAFETY_FORWARD as FORWARD
from helpers import SAFETY_HEAD as HEAD
from helpers import hand_keypoints as _hand
from helpers import moving_arm as _moving


@pytest.mark.slow
def test_a_run_reports_its_safety_and_records_the_separation(tmp_path):
    from hair.record import RecordConfig
    from hair.record.plot import read_series
    from hair.runner import run_scenario
    from hair.scenario import load_scenario

    result = run_scenario(load_scenario("ssm_reach_across"), out=tmp_path, record_config=RecordConfig(images_hz=0))
    s = json.loads((tmp_path / "summary.json").read_text())["safety"]
    for key in ("least_margin_m", "violations", "contacts", "protective_stops", "time_stopped_s", "time_slowed_s",
                "throughput_per_min", "least_hand_arm_distance_m", "least_separation_m"):
        assert key in s
    assert s["mode"] == "scale" and s["violations"] == 0 and s["contacts"] == 0
    series = read_series(tmp_path / "recording.rrd", "safety")
    assert set(series) == {"d", "S_p", "margin", "scale"}
    assert len(series["margin"].t) == len(result.estimates)
    assert np.allclose(series["margin"].values, [tk.separation.margin for tk in result.coworker.safety_ticks])


@pytest.mark.slow
def test_the_cli_runs_a_scenario_under_a_chosen_mode_and_refuses_one_without_an_arm(tmp_path, capsys):
    from hair.cli import main

    assert main(["run", "ssm_lunge", "--safety", "stop", "--out", str(tmp_path / "a"), "--no-record", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "safety (stop)" in out and "0 violations" in out
    assert main(["run", "paper_test1", "--safety", "stop", "--out", str(tmp_path / "b"), "--no-record"]) == 2
    assert "has no arm" in capsys.readouterr().err
