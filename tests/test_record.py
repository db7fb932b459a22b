"""Recordings hold the workcell, the worker, the estimate and the robot, and survive interruptions."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import rerun as rr
from helpers import free_port, popen, rerun_server
from rerun.chunk import RrdReader

from hair.cli import main
from hair.estimation import GoalEstimator
from hair.record import RecordConfig, wxyz_from_xyzw, xyzw_from_wxyz
from hair.record.columns import _strips
from hair.record.plot import read_probabilities, read_series, read_texts
from hair.runner import run_scenario
from hair.scenario import load_scenario


@pytest.fixture(autouse=True)
def strict():
    rr.set_strict_mode(True)  # SDK misuse fails instead of warning
    yield
    rr.set_strict_mode(False)


def _entities(path):
    return {chunk.entity_path for chunk in RrdReader(str(path)).store().stream()}


def test_quaternion_conventions_round_trip(rng):
    q = rng.normal(size=(10, 4))
    np.testing.assert_array_equal(wxyz_from_xyzw(xyzw_from_wxyz(q)), q)
    np.testing.assert_array_equal(xyzw_from_wxyz(np.array([1.0, 2, 3, 4])), [2, 3, 4, 1])


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper_test1")
    rr.set_strict_mode(True)
    result = run_scenario(load_scenario("paper_test1"), out=out, record_config=RecordConfig(images_hz=5))
    return result, out / "recording.rrd"


@pytest.mark.slow
def test_the_recording_holds_workcell_worker_and_estimate(paper_run):
    _, rrd = paper_run
    entities = _entities(rrd)
    for link in ("base_link", "shoulder_link", "upper_arm_link", "forearm_link", "wrist_1_link", "wrist_2_link", "wrist_3_link"):
        assert f"/world/ur5/{link}" in entities and f"/world/ur5/{link}/mesh" in entities
    for goal in ("cylinder", "cube", "sphere"):
        assert f"/world/goals/{goal}" in entities and f"/estimate/probability/{goal}" in entities
        assert f"/truth/{goal}" in entities and f"/estimate/validation/{goal}" in entities
    for name in ("/world/table/table_top", "/world/human/head", "/world/human/head/hmd", "/world/human/gaze",
                 "/world/human/hand_right/keypoints", "/world/human/hand_right/bones", "/world/human/arm_right",
                 "/estimate/state", "/estimate/action",
                 "/estimate/probability/unknown", "/estimate/probability/irrational", "/estimate/tracking"):
        assert name in entities, name


@pytest.mark.slow
def test_logged_probabilities_equal_the_runs_estimates_and_cover_the_run(paper_run):
    result, rrd = paper_run
    series = read_probabilities(rrd)
    t = np.array([e.t for e in result.estimates])
    probs = np.array([e.probs for e in result.estimates])
    labels = result.estimates[0].labels
    for k, label in enumerate(labels):
        np.testing.assert_allclose(series[label].t, t, atol=1e-6)
        np.testing.assert_allclose(series[label].values, probs[:, k], atol=1e-12)
    assert series["cylinder"].t[0] == 0.0
    assert series["cylinder"].t[-1] == pytest.approx(result.summary["sim_time_s"], abs=0.02)
    assert series["cube"].colour[:3] == (204, 38, 38)  # the cube's red


def test_hmd_images_are_logged_at_the_configured_rate(paper_run):
    result, rrd = paper_run
    images = 0
    for chunk in RrdReader(str(rrd)).store().stream():
        if chunk.entity_path == "/world/human/head/hmd" and not chunk.is_static:
            images += chunk.num_rows
    assert images == pytest.approx(result.summary["sim_time_s"] * 5, abs=2)


@pytest.mark.slow
def test_a_robot_run_records_the_ghost_the_hologram_the_plan_and_the_events(tmp_path):
    run_scenario(load_scenario("yield_random"), out=tmp_path, record_config=RecordConfig(images_hz=0))
    entities = _entities(tmp_path / "recording.rrd")
    assert {"/world/ghost/forearm_link", "/world/ghost/forearm_link/mesh", "/world/hologram",
            "/world/ur5/plan", "/robot/events", "/robot/goal"} <= entities
    events = [c for c in RrdReader(str(tmp_path / "recording.rrd")).store().stream() if c.entity_path == "/robot/events"]
    texts = [str(x) for c in events for x in c.to_record_batch().column("TextLog:text").to_pylist()]
    assert any("yielded" in x for x in texts) and any("chosen" in x for x in texts)


def test_a_failing_run_still_leaves_its_recording_and_says_what_failed(tmp_path, monkeypatch):
    calls = {"n": 0}
    update = GoalEstimator.update

    def failing(self, obs):
        calls["n"] += 1
        if calls["n"] > 120:
            raise RuntimeError("sensor cable pulled")
        return update(self, obs)

    monkeypatch.setattr(GoalEstimator, "update", failing)
    with pytest.raises(RuntimeError, match="sensor cable pulled"):
        run_scenario(load_scenario("paper_test1"), out=tmp_path, record_config=RecordConfig(images_hz=0))
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "failed" and "sensor cable pulled" in summary["error"]
    series = read_probabilities(tmp_path / "recording.rrd")
    assert len(series["cube"].t) == 120  # everything up to the failure


@pytest.mark.slow
def test_sigint_leaves_a_readable_recording_and_an_interrupted_summary(tmp_path):
    out = tmp_path / "run"
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = popen(
        [sys.executable, "-m", "hair.cli", "run", "paper_test3", "--out", str(out), "--pace", "2",
         "--images-hz", "0", "--quiet"], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.time() + 60
    while not (out / "recording.rrd").exists() and time.time() < deadline:
        time.sleep(0.1)
    time.sleep(2.5)  # about 5 s of the 15 s scenario at twice real time
    proc.send_signal(signal.SIGINT)
    _stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr.decode()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted"
    series = read_probabilities(out / "recording.rrd")
    last = series["sphere"].t[-1]
    assert 1.0 < last < 14.0
    assert last == pytest.approx(summary["sim_time_s"], abs=0.05)
    events = read_series(out / "recording.rrd", "estimate")
    assert "tracking" in events


@pytest.mark.slow
def test_hair_plot_draws_a_grid_from_several_recordings(paper_run, tmp_path):
    _, rrd = paper_run
    fig = tmp_path / "grid.png"
    assert main(["plot", str(rrd), str(rrd.parent), "-o", str(fig), "--title", "a", "--title", "b"]) == 0
    assert fig.stat().st_size > 10_000
    assert main(["plot", str(tmp_path / "missing.rrd"), "-o", str(fig)]) == 2


def test_a_broken_recording_is_a_clear_error(tmp_path):
    from hair.record.plot import RecordingReadError

    bad = tmp_path / "broken.rrd"
    bad.write_bytes(b"this is not a recording")
    with pytest.raises(RecordingReadError, match="broken.rrd"):
        read_probabilities(bad)
    assert main(["plot", str(bad), "-o", str(tmp_path / "x.png")]) == 2


def test_bad_record_settings_are_rejected():
    from hair.errors import InvalidInputError

    with pytest.raises(InvalidInputError, match="images_hz"):
        RecordConfig(images_hz=-1)
    with pytest.raises(InvalidInputError, match="flush_every_s"):
        RecordConfig(flush_every_s=0)


@pytest.mark.slow
@pytest.mark.net
def test_connect_streams_the_run_live_to_a_rerun_server(tmp_path):
    """`hair run --connect` streams to a running Rerun server (here the viewer-less `rerun --save`,
    which writes what it receives): the live stream holds the same probabilities as the run."""
    live = tmp_path / "live.rrd"
    with rerun_server(live) as port:
        result = run_scenario(load_scenario("tracking_loss"), out=tmp_path / "run", connect=port,
                              record_config=RecordConfig(images_hz=0))
    series = read_probabilities(live)
    probs = np.array([e.probs for e in result.estimates])
    for k, label in enumerate(result.estimates[0].labels):
        np.testing.assert_allclose(series[label].values, probs[:, k], atol=1e-12)
    np.testing.assert_allclose(read_probabilities(tmp_path / "run" / "recording.rrd")["cube"].values, probs[:, 1])


@pytest.mark.parametrize("target, fragment", [
    ("http://127.0.0.1:9876/proxy", "connect must be a port or a URL like rerun\\+http"),
    ("rerun+http://127.0.0.1:9876", "path /proxy\\), got 'rerun\\+http://127.0.0.1:9876'"),
    ("70000", "connect port must lie in 1..65535, got '70000'"),
])
def test_a_malformed_connect_address_is_refused_before_running(tmp_path, capsys, target, fragment):
    from hair.record import grpc_url

    with pytest.raises(ValueError, match=fragment):
        grpc_url(target)
    assert main(["run", "tracking_loss", "--out", str(tmp_path / "run"), "--connect", target]) == 2
    assert not (tmp_path / "run").exists()
    assert grpc_url(9876) == "rerun+http://127.0.0.1:9876/proxy"


def _view_web_argv(rrd, web: int, grpc: int) -> list[str]:
    return [sys.executable, "-m", "hair.cli", "view", str(rrd), "--web", "--web-port", str(web), "--port", str(grpc)]


def _serve_web(rrd, web: int, grpc: int):
    """`hair view RRD --web` started, polled until its page answers (30 s at most): the process and the
    last HTTP status (None if it never answered)."""
    import urllib.request

    proc = popen(_view_web_argv(rrd, web, grpc), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                 env=dict(os.environ, BROWSER="true"))
    status, deadline = None, time.time() + 30
    while status != 200 and time.time() < deadline and proc.poll() is None:
        try:
            status = urllib.request.urlopen(f"http://127.0.0.1:{web}/", timeout=2).status
        except OSError:
            time.sleep(0.2)
    return proc, status


@pytest.mark.slow
def test_view_web_serves_the_recording_to_a_browser_without_a_display(paper_run):
    """`hair view --web` needs no display: the viewer is served over HTTP."""

    _, rrd = paper_run
    web, grpc = free_port(), free_port()
    proc, status = _serve_web(rrd, web, grpc)
    try:
        assert status == 200, proc.stdout.read1().decode() if proc.poll() is not None else "no answer"
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.communicate(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()


def test_view_refuses_a_missing_recording_and_bad_ports(tmp_path, capsys):
    assert main(["view", str(tmp_path / "nothing.rrd")]) == 2
    assert "no recording at" in capsys.readouterr().err
    (tmp_path / "x.rrd").write_bytes(b"")
    assert main(["view", str(tmp_path / "x.rrd"), "--web", "--web-port", "70000"]) == 2
    assert "--web-port must lie in 0..65535, got 70000" in capsys.readouterr().err


@pytest.mark.slow
def test_the_hand_actions_are_read_back_and_drawn_beneath_the_probabilities(tmp_path):
    result = run_scenario(load_scenario("stop_gesture"), out=tmp_path / "run", record_config=RecordConfig(images_hz=0))
    texts = read_texts(tmp_path / "run" / "recording.rrd", "estimate/action")
    assert [label for _, label in texts] == [seg[2] for seg in result.summary["actions"]]
    np.testing.assert_allclose([t for t, _ in texts], [seg[0] for seg in result.summary["actions"]], atol=1e-6)
    fig = tmp_path / "band.png"
    assert main(["plot", str(tmp_path / "run"), "-o", str(fig)]) == 0
    assert fig.stat().st_size > 10_000
    assert read_texts(tmp_path / "run" / "recording.rrd", "estimate/nothing") == []


@pytest.mark.slow
def test_the_pointing_ray_is_recorded_while_the_hand_points(tmp_path):
    result = run_scenario(load_scenario("point_goal"), out=tmp_path, record_config=RecordConfig(images_hz=0))
    times = []
    for chunk in RrdReader(str(tmp_path / "recording.rrd")).store().stream():
        if chunk.entity_path == "/world/human/hand_right/pointing" and not chunk.is_static:
            batch = chunk.to_record_batch()
            if "LineStrips3D:strips" in batch.schema.names:
                strips = batch.column("LineStrips3D:strips").to_pylist()
                t = batch.column("sim_time").cast("int64").to_numpy(zero_copy_only=False) * 1e-9
                times += [float(x) for x, strip in zip(t, strips) if strip]
    pointing = [seg for seg in result.summary["actions"] if seg[2] == "point"]
    assert times and len(pointing) == 2
    assert all(any(a - 1e-6 <= x <= b + 1e-6 for a, b, _ in pointing) for x in times)  # only while pointing


def test_a_viewer_window_without_a_display_is_refused_with_what_to_do_instead(tmp_path, monkeypatch, capsys):
    (tmp_path / "recording.rrd").write_bytes(b"")
    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["view", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "no display" in err and "--web" in err
    assert main(["run", "paper_test1", "--spawn", "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert "no display" in err and "--connect" in err
    assert not (tmp_path / "run").exists()  # refused before running


@pytest.mark.slow
def test_a_replayed_trace_is_recorded_for_the_viewer_and_hair_plot(paper_run, tmp_path):
    from hair.estimation import TwoHandEstimator
    from hair.formats.trace import read_goals, read_reaches, read_trace
    from hair.record import record_trace
    from hair.types import Observation

    result, rrd = paper_run
    run = rrd.parent
    goals, reaches = read_goals(run / "goals.json"), read_reaches(run / "reaches.csv")
    # The run's own trace, with a left hand resting at the worker's left: a two-hand replay.
    observations = [Observation(o.t, o.hand, o.head, o.gaze, o.keypoints, left_hand=[0.2, 0.3, 0.8])
                    for o in read_trace(run / "trace.csv")]
    estimates = TwoHandEstimator(goals).run(observations)
    out = tmp_path / "replay.rrd"
    assert main(["estimate", str(run / "trace.csv"), "--goals", str(run / "goals.json"), "--reaches",
                 str(run / "reaches.csv"), "--record", str(out)]) == 0
    entities = _entities(out)
    for name in ("/world/goals/cube", "/world/human/head", "/world/human/gaze", "/world/human/hand_right/point",
                 "/world/human/hand_right/keypoints", "/world/human/hand_right/bones", "/estimate/state",
                 "/estimate/action", "/estimate/tracking", "/truth/cube", "/estimate/probability/irrational"):
        assert name in entities, name
    series = read_probabilities(out)
    # The trace rounds to 1 um and 1e-6: the replay matches the run to that.
    np.testing.assert_allclose(series["cube"].values, [e.probs[1] for e in result.estimates], atol=1e-4)
    truth = read_series(out, "truth")["sphere"]
    inside = (truth.t >= reaches[2].t_start) & (truth.t <= reaches[2].t_end)
    assert truth.values[inside].min() == 1.0 and truth.values[~inside].max() == 0.0
    # The library call, two hands: the left hand and the active hand are in it too.
    two = record_trace(tmp_path / "two.rrd", goals, observations, estimates)
    assert {"/world/human/hand_left/point", "/estimate/hand"} <= _entities(two)
    assert [text for _, text in read_texts(two, "estimate/hand")] == ["right"]
    with pytest.raises(ValueError, match="one estimate .* per observation"):
        record_trace(tmp_path / "bad.rrd", goals, observations, estimates[:-1])
    # (a live stream is recorded too: tests/test_hostile_input.py)


@pytest.mark.slow
def test_a_two_hand_run_records_both_hands(tmp_path):
    result = run_scenario(load_scenario("two_hands"), out=tmp_path, record_config=RecordConfig(images_hz=0))
    rrd = tmp_path / "recording.rrd"
    entities = _entities(rrd)
    for name in ("/world/human/hand_left/keypoints", "/world/human/hand_left/bones", "/world/human/arm_left",
                 "/world/human/hand_right/keypoints", "/estimate/hand", "/estimate/left_action"):
        assert name in entities, name
    hands = [text for _, text in read_texts(rrd, "estimate/hand")]
    assert hands[0] == "right" and "left" in hands
    assert [text for _, text in read_texts(rrd, "estimate/left_action")][-1] == result.actions["left"][-1].label
    from hair.record.plot import plot_recordings

    figure = plot_recordings([rrd], tmp_path / "two.png")  # a row per hand in the action band
    assert figure.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("shape", [(5, 2, 3), (4, 3, 3), (0, 2, 3)])
def test_line_strips_are_built_as_the_sdk_builds_them(shape):
    # hair.record builds equal-length strips as one Arrow array; it must be the SDK's own array.
    strips = np.random.default_rng(0).random(shape)
    expected = rr.components.LineStrip3DBatch(strips if len(strips) else []).as_arrow_array()
    assert _strips(strips).equals(expected)


@pytest.mark.slow
def test_sigterm_on_view_web_frees_its_ports_and_a_busy_port_is_refused(paper_run, tmp_path):
    """SIGTERM (as `timeout` sends) stops the viewer with `hair view`; the next one can serve again."""
    import socket

    _, rrd = paper_run
    web, grpc = free_port(), free_port()
    proc, status = _serve_web(rrd, web, grpc)
    assert status == 200
    assert proc.stdout.readline().decode().startswith(f"serving the web viewer at http://127.0.0.1:{web}")
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=20) == 130
    deadline = time.time() + 10
    while time.time() < deadline:  # the viewer's processes are gone: both ports bind again
        try:
            for port in (web, grpc):
                with socket.socket() as sock:
                    sock.bind(("127.0.0.1", port))
            break
        except OSError:
            time.sleep(0.2)
    else:
        pytest.fail("the viewer still holds its ports after SIGTERM")
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", web))
        busy.listen()
        out = subprocess.run(_view_web_argv(rrd, web, grpc), capture_output=True, text=True, timeout=30, check=False)
    assert out.returncode == 2 and f"port {web} on 127.0.0.1 is in use" in out.stderr


def test_connect_to_a_port_nothing_listens_on_is_refused_at_once(tmp_path, capsys):
    port = free_port()
    started = time.monotonic()
    assert main(["run", "tracking_loss", "--out", str(tmp_path / "run"), "--connect", str(port)]) == 2
    assert f"no viewer or server listens at 127.0.0.1:{port}" in capsys.readouterr().err
    assert time.monotonic() - started < 20  # not the SDK's half-minute of retries
    assert not (tmp_path / "run").exists()
