"""Perception on HMD depth: back-projection, referencing the arm from a rough guess, goal detection,
and runs on what the HMD perceived."""

import math
from pathlib import Path

import numpy as np
import pytest
import rerun as rr
from rerun.chunk import RrdReader

from hair.errors import InvalidInputError
from hair.perception import (
    GoalSpec,
    ReferencingError,
    backproject,
    detect_goals,
    perturb_pose,
    reference,
)
from hair.perception.referencing import pose_error
from hair.record import RecordConfig
from hair.record.plot import read_texts
from hair.robot.surface import arm_surface
from hair.robot.ur5 import HOME_QPOS
from hair.runner import run_scenario
from hair.scenario import load_scenario
from hair.sim.depth import DepthCamera
from hair.sim.layout import load_layout
from hair.sim.survey import SurveyConfig, SurveyError, goal_specs, survey
from hair.sim.workcell import Workcell
from hair.types import Intrinsics


@pytest.fixture(scope="module")
def surveyed():
    layout = load_layout("paper_arc")
    cell = Workcell(layout)
    return layout, cell, survey(cell, SurveyConfig(guess_m=0.0, guess_deg=0.0), np.random.default_rng(0))


def _true_base(cell) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = cell.mount_rot, cell.mount_pos
    return T


def test_backprojection_puts_the_image_edge_at_half_the_field_of_view():
    k = Intrinsics.from_fovy(40, 30, 60.0)
    pts, index = backproject(np.full((30, 40), 2.0), k)
    assert pts.shape == (1200, 3) and index.tolist() == list(range(1200))
    assert np.allclose(pts[:, 2], 2.0)
    # Pixel centres: the outermost row sits half a pixel inside the edge of the field of view.
    edge = 2.0 * math.tan(math.radians(30.0))
    assert np.isclose(pts[:, 1].min(), -edge * (1 - 1 / 30)) and np.isclose(pts[:, 1].max(), edge * (1 - 1 / 30))
    none = backproject(np.where(np.arange(1200).reshape(30, 40) % 2 == 0, 0.0, np.nan), k)[0]
    assert none.shape == (0, 3)


@pytest.mark.slow
def test_the_rendered_depth_back_projects_onto_the_scene(surveyed):
    layout, _, result = surveyed
    frame = result.frames[1]  # the worker looking at the goals
    k, T = frame.intrinsics, frame.T_world_camera
    top = np.array(layout.object("cube").grasp_point) - [0.0, 0.0, 0.012]  # the cube's top-face centre
    cam = np.linalg.inv(T) @ np.append(top, 1.0)
    u, v = int(k.fx * cam[0] / cam[2] + k.cx), int(k.fy * cam[1] / cam[2] + k.cy)
    pts, index = backproject(frame.depth, k, T)
    hit = pts[index == v * k.width + u]
    assert hit.shape == (1, 3) and np.linalg.norm(hit[0] - top) < 0.008


@pytest.mark.slow
def test_the_arm_model_fits_the_rendered_arm_at_the_true_pose(surveyed):
    _, cell, result = surveyed
    fit = reference(result.cloud, result.model, _true_base(cell), yaw_starts=(0.0,))
    assert fit.fitness > 0.95 and fit.rmse_m < 0.004  # 3 mm depth noise
    dt, dr = pose_error(fit.T_cloud_base, _true_base(cell))
    assert dt < 0.002 and dr < math.radians(0.2)


@pytest.mark.slow
@pytest.mark.parametrize("off_m, off_deg", [(0.05, 5.0), (0.10, 10.0)])
def test_referencing_recovers_the_arm_from_a_rough_guess(surveyed, off_m, off_deg):
    _, cell, result = surveyed
    truth = _true_base(cell)
    rng = np.random.default_rng(7)
    for _ in range(4):
        guess = perturb_pose(truth, off_m, off_deg, rng)
        off = pose_error(guess, truth)
        assert np.isclose(off[0], off_m) and np.isclose(off[1], math.radians(off_deg))
        fit = reference(result.cloud, result.model, guess, margin=off_m + 0.08)
        dt, dr = pose_error(fit.T_cloud_base, truth)
        assert dt < 0.003 and dr < math.radians(0.3), (dt, math.degrees(dr))
        assert np.isclose(fit.correction_m, off_m, atol=0.003)


@pytest.mark.slow
def test_a_guess_too_far_off_fails_loudly_never_silently(surveyed):
    _, cell, result = surveyed
    truth = _true_base(cell)
    rng = np.random.default_rng(3)
    failures = 0
    for _ in range(6):
        guess = perturb_pose(truth, 0.35, 60.0, rng)
        try:
            fit = reference(result.cloud, result.model, guess, margin=0.4)
        except ReferencingError as exc:
            failures += 1
            assert "fitness" in str(exc) or "cloud points" in str(exc)
            continue
        assert pose_error(fit.T_cloud_base, truth)[0] < 0.005  # a result it returns is right
    assert failures >= 1
    far = truth.copy()
    far[:3, 3] += [3.0, 0.0, 0.0]
    with pytest.raises(ReferencingError, match="within margin"):
        reference(result.cloud, result.model, far)


def test_the_arm_model_moves_with_the_joints():
    home = arm_surface(HOME_QPOS)
    q = np.array(HOME_QPOS) + [0.5, 0.0, 0.0, 0.0, 0.0, 0.0]
    turned = arm_surface(q)
    assert home.shape == turned.shape and home.shape[0] > 10000
    # Turning the shoulder pan joint rotates every point but the base link's about the base's z axis.
    c, s = math.cos(0.5), math.sin(0.5)
    rotated = np.linalg.norm(turned - home @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]).T, axis=1) < 1e-9
    still = np.linalg.norm(turned - home, axis=1) < 1e-9
    assert (rotated | still).all() and rotated.sum() > 5 * still.sum() > 0


def test_goals_are_detected_where_they_are(surveyed):
    layout, _, result = surveyed
    assert sorted(result.detections) == sorted(o.name for o in layout.objects)
    for goal in result.goals:
        assert np.linalg.norm(goal.position - layout.object(goal.id).grasp_point) < 0.01, goal
    errors = result.goal_errors(layout)
    assert 0.0 < max(errors.values()) < 0.01  # detected, so not the layout's exact points


def test_a_frame_without_the_goals_detects_none_of_them(surveyed):
    layout, _, result = surveyed
    frame = result.frames[0]  # the worker looking at the arm, above the table's goals
    seen = detect_goals(frame.rgb, frame.depth, frame.intrinsics, frame.T_world_camera, goal_specs(layout))
    assert set(seen) < {o.name for o in layout.objects}
    assert detect_goals(frame.rgb, frame.depth, frame.intrinsics, frame.T_world_camera,
                        [GoalSpec("magenta", (1.0, 0.0, 1.0), 0.03, 0.03)]) == {}


@pytest.mark.slow
def test_six_goals_are_detected_on_the_table():
    layout = load_layout("table_six")
    result = survey(Workcell(layout), SurveyConfig(), np.random.default_rng(1))
    assert max(result.goal_errors(layout).values()) < 0.015
    assert result.base_error[0] < 0.003


@pytest.mark.slow
def test_bad_perception_input_is_rejected(surveyed):
    _, cell, result = surveyed
    truth = _true_base(cell)
    cloud = result.cloud.copy()
    cloud[5, 1] = np.nan
    with pytest.raises(InvalidInputError, match=r"cloud must be finite.*row 5"):
        reference(cloud, result.model, truth)
    with pytest.raises(InvalidInputError, match=r"model must have shape \(n, 3\)"):
        reference(result.cloud, result.model[:, :2], truth)
    skew = truth.copy()
    skew[0, 0] = 2.0
    with pytest.raises(InvalidInputError, match="guess must be a rigid transform"):
        reference(result.cloud, result.model, skew)
    with pytest.raises(InvalidInputError, match="margin"):
        reference(result.cloud, result.model, truth, margin=-1.0)
    with pytest.raises(InvalidInputError, match="yaw_starts"):
        reference(result.cloud, result.model, truth, yaw_starts=())
    with pytest.raises(InvalidInputError, match="translation_m"):
        perturb_pose(truth, -0.1, 5.0, np.random.default_rng(0))
    frame = result.frames[1]
    with pytest.raises(InvalidInputError, match=r"rgb must have shape \(240, 320, 3\)"):
        detect_goals(frame.rgb[:10], frame.depth, frame.intrinsics, frame.T_world_camera, [])
    with pytest.raises(InvalidInputError, match="goal 'x': rgb"):
        detect_goals(frame.rgb, frame.depth, frame.intrinsics, frame.T_world_camera,
                     [GoalSpec("x", (2.0, 0, 0), 0.03, 0.03)])
    with pytest.raises(InvalidInputError, match="duplicates"):
        specs = goal_specs(load_layout("paper_arc"))
        detect_goals(frame.rgb, frame.depth, frame.intrinsics, frame.T_world_camera, specs + specs[:1])
    with pytest.raises(InvalidInputError, match=r"depth must have shape"):
        backproject(np.zeros((3, 3)), frame.intrinsics)
    with pytest.raises(InvalidInputError, match="guess_m"):
        SurveyConfig(guess_m=float("nan"))
    with pytest.raises(InvalidInputError, match="needs a seeded rng"):
        DepthCamera(cell).capture(noise_m=0.01)


@pytest.mark.slow
def test_a_survey_that_cannot_reference_says_why():
    cell = Workcell(load_layout("paper_arc"))
    with pytest.raises(SurveyError, match="could not reference the robot"):
        survey(cell, SurveyConfig(guess_m=1.5, guess_deg=0.0), np.random.default_rng(0))


@pytest.fixture(scope="module")
def assist_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("survey_assist")
    rr.set_strict_mode(True)  # SDK misuse in the survey's logging fails
    try:
        yield run_scenario(load_scenario("survey_assist"), seed=0, out=out, record_config=RecordConfig(images_hz=0))
    finally:
        rr.set_strict_mode(False)


@pytest.mark.slow
def test_assist_on_what_the_hmd_perceived_reaches_the_true_goals(assist_run):
    result = assist_run
    s = result.summary["survey"]
    assert np.isclose(s["guess_error_m"], 0.10) and np.isclose(s["guess_error_deg"], 10.0)
    assert s["base_error_m"] < 0.003 and s["max_goal_error_m"] < 0.01
    # The estimator ran on the detected goal points, and still names each goal in turn.
    assert [r["final_estimate"] for r in result.summary["reaches"]] == ["cylinder", "sphere", "cube"]
    # The arm planned with what it perceived and ends within a centimetre of the true hover pose.
    layout = load_layout("paper_arc")
    true_hover = np.array(layout.object("cube").grasp_point) + [0.0, 0.0, result.coworker.config.hover_m]
    assert not np.allclose(result.coworker.hover["cube"], true_hover)
    assert np.linalg.norm(result.coworker.ticks[-1].tool - true_hover) < 0.01


@pytest.mark.slow
def test_the_recording_shows_the_survey(assist_run):
    rrd = assist_run.summary["recording"]
    entities = {chunk.entity_path for chunk in RrdReader(rrd).store().stream()}
    for name in ("cloud", "arm_guess", "arm_referenced", "goals", "depth_camera_0/rgb", "depth_camera_1/depth"):
        assert f"/world/survey/{name}" in entities
    texts = [text for _, text in read_texts(rrd, "robot/events")]
    assert any(text.startswith("survey: referenced the arm") for text in texts)


@pytest.mark.slow
def test_the_cli_runs_on_a_survey_and_rejects_a_malformed_guess(capsys, tmp_path):
    import json

    from hair.cli import main

    assert main(["run", "tracking_loss", "--survey", "0.08,8", "--out", str(tmp_path), "--quiet", "--no-record"]) == 0
    assert "survey: arm referenced to" in capsys.readouterr().out
    survey_summary = json.loads((tmp_path / "summary.json").read_text())["survey"]
    assert np.isclose(survey_summary["guess_error_m"], 0.08) and survey_summary["base_error_m"] < 0.003

    with pytest.raises(SystemExit):
        main(["run", "paper_test1", "--survey", "0.1"])
    assert "--survey takes M,DEG" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.parametrize("suffix", [".npy", ".ply", ".csv"])
def test_hair_reference_finds_the_arm_in_a_cloud_file(surveyed, tmp_path, suffix, capsys):
    import json

    import plyfile

    from hair.cli import main

    _, cell, result = surveyed
    path = tmp_path / f"cloud{suffix}"
    points = result.cloud[::2]
    if suffix == ".npy":
        np.save(path, points)
    elif suffix == ".ply":
        vertex = np.array([tuple(p) for p in points], dtype=[("x", "f4"), ("y", "f4"), ("z", "f4")])
        plyfile.PlyData([plyfile.PlyElement.describe(vertex, "vertex")]).write(str(path))
    else:
        np.savetxt(path, points, delimiter=",", header="x,y,z", comments="")
    out, rrd = tmp_path / "ref.json", tmp_path / "ref.rrd"
    assert main(["reference", str(path), "--guess", "0.8,0.05,0.77,82", "-o", str(out), "--rrd", str(rrd)]) == 0
    entities = {chunk.entity_path for chunk in RrdReader(str(rrd)).store().stream()}
    assert {"/world/survey/cloud", "/world/survey/arm_guess", "/world/survey/arm_referenced"} <= entities
    written = json.loads(out.read_text())
    dt, dr = pose_error(np.array(written["T_cloud_base"]), _true_base(cell))
    assert written["status"] == "ok" and dt < 0.003 and dr < math.radians(0.3)
    assert "heading 90.0" in capsys.readouterr().out
    # A guess nowhere near the arm fails with exit status 1 and says why; so does a fit that had to turn
    # the guessed heading further than --max-turn-deg allows.
    assert main(["reference", str(path), "--guess", "3,3,0,0"]) == 1
    assert "cloud points lie within margin" in capsys.readouterr().err
    assert main(["reference", str(path), "--guess", "0.8,0.05,0.77,70", "--max-turn-deg", "10"]) == 1
    assert "(max_turn_deg=10.0)" in capsys.readouterr().err


def test_broken_cloud_files_are_clear_errors(tmp_path):
    from hair.errors import TraceFormatError
    from hair.perception.io import read_cloud

    (tmp_path / "bad.ply").write_text("garbage")
    with pytest.raises(TraceFormatError, match=r"bad.ply: not a readable .ply point cloud"):
        read_cloud(tmp_path / "bad.ply")
    (tmp_path / "bad.csv").write_text("x,y,z\n0,0,0\n1,two,3\n")
    with pytest.raises(TraceFormatError, match=r"bad.csv: line 3: expected x, y, z numbers"):
        read_cloud(tmp_path / "bad.csv")
    (tmp_path / "short.xyz").write_text("0 0 0\n1 2\n")
    with pytest.raises(TraceFormatError, match=r"short.xyz: line 2: expected x, y, z, got 2"):
        read_cloud(tmp_path / "short.xyz")
    np.save(tmp_path / "nan.npy", np.array([[0.0, 0.0, 0.0], [np.nan, 1.0, 2.0]]))
    with pytest.raises(InvalidInputError, match=r"nan.npy points must be finite.*row 1"):
        read_cloud(tmp_path / "nan.npy")
    with pytest.raises(InvalidInputError, match="must be one of"):
        read_cloud(tmp_path / "cloud.obj")
    with pytest.raises(InvalidInputError, match="no such point cloud file"):
        read_cloud(tmp_path / "missing.ply")
    np.save(tmp_path / "flat.npy", np.zeros((4, 2)))
    with pytest.raises(InvalidInputError, match=r"must have shape \(n, 3\)"):
        read_cloud(tmp_path / "flat.npy")


@pytest.mark.slow
def test_a_surveyed_run_is_deterministic_for_its_seed(assist_run):
    again = run_scenario(load_scenario("survey_assist"), seed=0)
    assert again.summary["survey"] == assist_run.summary["survey"]
    assert all(np.array_equal(a.probs, b.probs) for a, b in zip(again.estimates, assist_run.estimates))
    np.testing.assert_array_equal(again.coworker.T_world_base, assist_run.coworker.T_world_base)


@pytest.mark.slow
def test_the_survey_references_an_arm_away_from_home():
    """The model follows the arm's joint angles: an arm posed anywhere is referenced as well."""
    import mujoco

    cell = Workcell(load_layout("paper_arc"))
    q = np.array(HOME_QPOS) + [0.6, -0.4, 0.5, 0.3, -0.7, 0.4]
    cell.data.qpos[cell.arm_qpos] = q
    mujoco.mj_forward(cell.model, cell.data)
    result = survey(cell, SurveyConfig(), np.random.default_rng(2))
    assert result.base_error[0] < 0.003 and result.base_error[1] < math.radians(0.3)
    assert result.referencing.fitness > 0.95


def test_rough_depth_with_dropouts_still_references_the_arm():
    """10 mm depth noise and a third of the pixels without a return: the support surface is found by
    its own spread, and the arm is still referenced to within a centimetre."""
    config = SurveyConfig(guess_m=0.10, guess_deg=10.0, depth_noise_m=0.01, depth_dropout=0.3)
    result = survey(Workcell(load_layout("paper_arc")), config, np.random.default_rng(0))
    assert result.base_error[0] < 0.01 and result.base_error[1] < math.radians(3.0)
    assert (result.frames[0].depth == 0).mean() > 0.3
    with pytest.raises(InvalidInputError, match="depth_dropout must be a finite number >= 0 and <= 0.95"):
        SurveyConfig(depth_dropout=1.0)


def test_an_upright_guess_turns_about_the_vertical_only(surveyed):
    _, cell, result = surveyed
    truth = _true_base(cell)
    guess = perturb_pose(truth, 0.1, 40.0, np.random.default_rng(4), upright=True)
    turn = truth[:3, :3].T @ guess[:3, :3]
    np.testing.assert_allclose(turn[:, 2], [0.0, 0.0, 1.0], atol=1e-12)
    assert np.isclose(pose_error(guess, truth)[1], math.radians(40.0))
    fit = reference(result.cloud, result.model, guess, margin=0.18)
    assert pose_error(fit.T_cloud_base, truth)[0] < 0.003


@pytest.mark.slow
def test_yield_on_what_the_hmd_perceived_still_never_conflicts():
    """The paper's first interaction on the surveyed cell: the arm plans with the referenced base and
    the detected goals, the estimator runs on the detected goals, and the arm still gives way."""
    result = run_scenario(load_scenario("yield_random"), seed=0, survey=SurveyConfig(guess_m=0.1, guess_deg=10.0))
    robot = result.summary["robot"]
    assert robot["conflicts"] == 0 and robot["abandoned"]
    assert all(a["goal"] == a["estimate"] for a in robot["abandoned"])


def test_a_goal_the_hmd_cannot_see_stops_the_survey_by_name():
    from hair.sim.layout import GoalObject, Layout

    paper = load_layout("paper_arc")
    behind = GoalObject("behind", "sphere", (0.03,), (0.9, 0.9, 0.1, 1.0), (-0.6, 0.0, 0.8))
    layout = Layout("with_a_goal_behind", "a goal behind the worker", (*paper.objects, behind))
    with pytest.raises(SurveyError, match=r"did not see goal\(s\) \['behind'\]; seen: \['cube', 'cylinder', 'sphere'\]"):
        survey(Workcell(layout), SurveyConfig(), np.random.default_rng(0))


def test_hair_detect_writes_the_goals_file_the_estimator_reads(surveyed, tmp_path, capsys):
    import json

    from PIL import Image

    from hair.cli import main
    from hair.formats.trace import read_goals

    layout, _, result = surveyed
    frame = result.frames[1]
    Image.fromarray(frame.rgb).save(tmp_path / "rgb.png")
    np.save(tmp_path / "depth.npy", frame.depth)
    Image.fromarray(np.round(frame.depth * 1000).astype(np.uint16)).save(tmp_path / "depth.png")
    (tmp_path / "pose.json").write_text(json.dumps({"T_world_camera": frame.T_world_camera.tolist()}))
    k = frame.intrinsics
    common = ["--rgb", str(tmp_path / "rgb.png"), "--intrinsics", f"{k.fx},{k.fy},{k.cx},{k.cy}",
              "--pose", str(tmp_path / "pose.json")]
    for depth in ("depth.npy", "depth.png"):  # metres, and millimetres in 16 bits
        out = tmp_path / f"goals_{depth}.json"
        assert main(["detect", *common, "--depth", str(tmp_path / depth), "--layout", "paper_arc", "-o", str(out)]) == 0
        goals = read_goals(out)
        assert [g.id for g in goals] == ["cylinder", "cube", "sphere"]
        for g in goals:
            assert np.linalg.norm(g.position - layout.object(g.id).grasp_point) < 0.01
    # A layout object not in view: the others are written, the missing one named, exit status 1.
    data = json.loads((Path(__file__).parents[1] / "scenes" / "layouts" / "paper_arc.json").read_text())
    data["goals"].append({"name": "behind", "shape": "sphere", "size": [0.03], "rgba": [0.9, 0.9, 0.1, 1],
                          "position": [-0.6, 0.0, 0.8]})
    (tmp_path / "layout.json").write_text(json.dumps(data))
    capsys.readouterr()
    assert main(["detect", *common, "--depth", str(tmp_path / "depth.npy"), "--layout", str(tmp_path / "layout.json"),
                 "-o", str(tmp_path / "some.json")]) == 1
    assert "not seen: ['behind']" in capsys.readouterr().err and len(read_goals(tmp_path / "some.json")) == 3
    # Mismatched or broken inputs are clear errors (exit status 2).
    assert main(["detect", *common, "--depth", str(tmp_path / "rgb.png"), "--layout", "paper_arc", "-o", str(out)]) == 2
    assert "--depth (h, w) of the same size" in capsys.readouterr().err
    (tmp_path / "bad.json").write_text("{not json")
    bad_pose = [c if c != str(tmp_path / "pose.json") else str(tmp_path / "bad.json") for c in common]
    assert main(["detect", *bad_pose, "--depth", str(tmp_path / "depth.npy"), "--layout", "paper_arc", "-o", str(out)]) == 2
    assert "is not readable JSON" in capsys.readouterr().err


def test_a_fit_turned_beyond_max_turn_deg_is_refused(surveyed):
    """The arm is nearly symmetric about its vertical axis, so only the guess tells a fit turned far
    from it apart: a guess 55 deg off in heading is found (the starts reach +-45 deg), and refused with
    the turn named when max_turn_deg allows less than the turn the fit needs."""
    _, cell, result = surveyed
    truth = _true_base(cell)
    guess = perturb_pose(truth, 0.05, 55.0, np.random.default_rng(7), upright=True)
    fit = reference(result.cloud, result.model, guess, margin=0.15)
    assert pose_error(fit.T_cloud_base, truth)[0] < 0.003
    assert math.degrees(fit.correction_rad) > 50.0
    with pytest.raises(ReferencingError, match=r"turned the guess by 5\d deg \(max_turn_deg=30\.0\)") as caught:
        reference(result.cloud, result.model, guess, margin=0.15, max_turn_deg=30.0)
    assert caught.value.result is not None and caught.value.result.fitness > 0.9
    with pytest.raises(InvalidInputError, match="max_turn_deg"):
        reference(result.cloud, result.model, guess, max_turn_deg=0.0)
