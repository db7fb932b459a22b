"""Importers of real recordings (hair.importers): Vicon CSV, BVH and ROS bags to session folders.

Each importer runs on small files the tests write; where ../shared/data is present, also on the real
Vicon recordings (skipped with a reason where it is not).
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from hair.bench.sessions import load_session
from hair.cli import main
from hair.errors import InvalidInputError, TraceFormatError
from hair.importers.bvh import read_bvh
from hair.importers.motion import Motion, frame_change, resample
from hair.importers.names import match_name
from hair.importers.rosbag import read_rosbag
from hair.importers.session import SessionOptions, find_goals, import_sessions, rests
from hair.importers.units import SKELETON_REACH_M, size_warning, unit_for
from hair.importers.vicon import CONVENTION, read_vicon, rotations
from hair.paths import recordings_dir

REAL = recordings_dir()
SEGMENTS = ("head", "right_hand", "left_hand")
GOALS = np.array([[0.5, 0.2, 0.8], [0.5, -0.2, 0.8]])


def _hand_path(rate: float) -> tuple[np.ndarray, np.ndarray]:
    """A right hand that rests at home, reaches goal 0, returns, reaches goal 1, returns, goal 0 again."""
    home = np.array([0.2, 0.0, 0.8])
    stops = [home, GOALS[0], home, GOALS[1], home, GOALS[0], home]
    points = []
    for a, b in itertools.pairwise(stops):
        s = np.linspace(0, 1, int(rate * 0.8), endpoint=False)[:, None]
        points += [np.repeat(a[None], int(rate * 0.6), axis=0), a + (b - a) * (10 * s**3 - 15 * s**4 + 6 * s**5)]
    points.append(np.repeat(stops[-1][None], int(rate * 0.6), axis=0))
    p = np.concatenate(points)
    return np.arange(p.shape[0]) / rate, p


def _write_vicon(path: Path, rate: float = 100.0, lose: slice | None = None, truncate: bool = False) -> np.ndarray:
    """A Vicon export of the hand path (mm, the head 1.5 m up facing +x under the measured convention)."""
    t, p = _hand_path(rate)
    head = np.tile([0.0, 0.0, 1.5], (t.size, 1))
    # Head angles whose rotation carries the measured forward axis onto +x, pitched down like the data's.
    angles = np.array([0.0, 0.0, -np.pi / 2])
    lines = ["\ufeffObjects", f"{rate:g}", ",," + ",".join(f"Global Angle {s}:{s},,,,,," for s in SEGMENTS),
             "Frame,Sub Frame" + ",RX,RY,RZ,TX,TY,TZ" * len(SEGMENTS), ",," + ",".join(["rad,rad,rad,mm,mm,mm"] * len(SEGMENTS))]
    for i in range(t.size):
        cells = [str(i + 1), "0"]
        for seg, pos in (("head", head[i]), ("right_hand", p[i]), ("left_hand", np.array([0.0, 0.3, 0.7]))):
            values = [*angles, *(pos * 1000)]
            if seg == "right_hand" and lose is not None and lose.start <= i < lose.stop:
                values = [""] * 6
            cells += [v if isinstance(v, str) else f"{v:.6f}" for v in values]
        lines.append(",".join(cells))
    if truncate:
        lines[-1] = lines[-1][: len(lines[-1]) // 2]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return p


def test_a_vicon_export_reads_as_metres_with_marker_loss_as_tracking_loss(tmp_path):
    p = _write_vicon(tmp_path / "a.csv", lose=slice(100, 110))
    m = read_vicon(tmp_path / "a.csv")
    assert m.t[1] == pytest.approx(0.01)
    np.testing.assert_allclose(m.hands["right"][:100], p[:100], atol=1e-6)
    assert np.isnan(m.hands["right"][100:110]).all() and np.isfinite(m.hands["right"][110]).all()
    np.testing.assert_allclose(m.head[0], [0, 0, 1.5])
    expected = rotations(np.array([[0.0, 0.0, -np.pi / 2]]), CONVENTION)[0] @ (np.array([0.15, 0.76, -0.64])
                                                                             / np.linalg.norm([0.15, 0.76, -0.64]))
    np.testing.assert_allclose(m.forward[0], expected, atol=1e-5)  # angles written to 6 decimals
    assert m.forward[0][0] > 0.7  # the segment's +y turned onto +x: the worker faces the goals
    obs = m.observations()
    assert obs[105].hand is None and obs[105].left_hand is not None


@pytest.mark.parametrize("broken, message", [
    (lambda p: p.write_text("t,hand_x\n0,1\n"), "line 1: not a Vicon 'Objects' export"),
    (lambda p: _write_vicon(p, truncate=True), r"line 905: 11 cells, a frame has 20 \(truncated file\?\)"),
    (lambda p: p.write_text("Objects\n100\n"), "truncated, the header needs 5 lines"),
])
def test_a_broken_vicon_file_is_one_line_naming_file_and_line(tmp_path, broken, message):
    path = tmp_path / "b.csv"
    broken(path)
    with pytest.raises(TraceFormatError, match=message) as info:
        read_vicon(path)
    assert str(path) in str(info.value) and "\n" not in str(info.value)


def test_a_missing_segment_is_named_with_those_there(tmp_path):
    _write_vicon(tmp_path / "a.csv")
    with pytest.raises(TraceFormatError, match=r"no segment 'right_wrist'; segments: \['head', 'left_hand', 'right_hand'"):
        read_vicon(tmp_path / "a.csv", hands={"right": "right_wrist"})


def test_resampling_delivers_the_hmd_rate_and_never_bridges_a_loss():
    t = np.arange(0, 1.0001, 0.01)
    hand = np.stack([t, 0 * t, 0 * t], axis=1)
    hand[40:45] = np.nan
    m = resample(Motion("x", t, None, None, {"right": hand}), 30.0)
    assert m.t.size == 31 and m.t[1] == pytest.approx(1 / 30)
    lost = np.isnan(m.hands["right"][:, 0])
    assert lost[np.abs(m.t - 0.42) < 0.02].all() and not lost[m.t < 0.38].any() and not lost[m.t > 0.46].any()
    np.testing.assert_allclose(m.hands["right"][~lost, 0], m.t[~lost], atol=1e-9)
    with pytest.raises(InvalidInputError, match="rate must be a positive number"):
        resample(m, 0.0)


@pytest.mark.slow
def test_goals_are_where_the_hand_rests_and_the_reaches_end_there(tmp_path):
    _write_vicon(tmp_path / "a.csv")
    m = read_vicon(tmp_path / "a.csv", hands={"right": "right_hand"})
    assert len(rests(m)) == 7
    goals = find_goals([m], SessionOptions(min_visits=2))
    # Home (visited 4 times) and goal 0 (twice) are found, goal 1 (once) is not a goal at min_visits 2.
    points = np.array([g.position for g in goals])
    assert len(goals) == 2
    assert min(np.linalg.norm(points - GOALS[0], axis=1)) < 0.005
    goals, _ = import_sessions([("a", m)], tmp_path / "out", SessionOptions(rate=30, min_visits=1))
    assert len(goals) == 3
    session = load_session(tmp_path / "out" / "a")
    truths = [r.truth for r in session]
    assert len(truths) == 6  # three reaches out and three back home
    home = next(g.id for g in goals if np.linalg.norm(g.position - [0.2, 0, 0.8]) < 0.01)
    assert truths[1::2] == [home] * 3 and len(set(truths[0::2])) == 2


def test_an_import_never_overwrites_and_leaves_nothing_half_written(tmp_path):
    _write_vicon(tmp_path / "a.csv")
    m = read_vicon(tmp_path / "a.csv")
    (tmp_path / "out" / "a").mkdir(parents=True)
    with pytest.raises(InvalidInputError, match="exists"):
        import_sessions([("a", m)], tmp_path / "out")
    still = Motion("s", np.arange(10) / 10, None, None, {"right": np.zeros((10, 3))})
    with pytest.raises(InvalidInputError, match="no goal found"):
        import_sessions([("b", still)], tmp_path / "out")
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["a"]


@pytest.mark.slow
def test_hair_import_vicon_writes_sessions_the_benchmark_scores(tmp_path, capsys):
    _write_vicon(tmp_path / "a.csv")
    _write_vicon(tmp_path / "b.csv")
    assert main(["import", "vicon", str(tmp_path / "a.csv"), str(tmp_path / "b.csv"), "-o", str(tmp_path / "s"),
                 "--rate", "30", "--left", ""]) == 0
    out = capsys.readouterr().out
    assert "2 goals" not in out and "12 reaches in 2 sessions" in out
    assert main(["bench", "quality", "--sessions", str(tmp_path / "s" / "a"), str(tmp_path / "s" / "b"),
                 "--estimators", "hair,nearest_goal", "--out", str(tmp_path / "bq"), "--quiet"]) == 0
    assert "12 reaches of 2 session folders" in capsys.readouterr().out
    assert main(["import", "vicon", str(tmp_path / "a.csv"), "-o", str(tmp_path / "s")]) == 2
    assert "exists" in capsys.readouterr().err


BVH = """HIERARCHY
ROOT hip
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT head
  {
    OFFSET 0 600 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 100 0
    }
  }
  JOINT right_hand
  {
    OFFSET -300 200 -400
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 0 -50
    }
  }
}
MOTION
Frames: {n}
Frame Time: 0.01
{frames}
"""


def _write_bvh(path: Path, n: int = 50, truncate: bool = False) -> None:
    frames = [f"0 {900 + 0.0:.1f} {-10.0 * i:.1f} 0 0 0 0 0 0 0 0 0" for i in range(n)]
    text = BVH.replace("{n}", str(n)).replace("{frames}", "\n".join(frames[:-1] if truncate else frames))
    path.write_text(text)


def test_a_bvh_file_reads_z_up_in_metres_and_round_trips_through_the_writer(tmp_path):
    _write_bvh(tmp_path / "a.bvh")
    m = read_bvh(tmp_path / "a.bvh", hands={"right": "right_hand"})
    assert m.t.size == 50 and m.t[1] == pytest.approx(0.01)
    # BVH y up -> z up; BVH z -> -y. The root walks along BVH -z, i.e. world +y.
    np.testing.assert_allclose(m.head[0], [0.0, 0.0, 1.5], atol=1e-6)
    np.testing.assert_allclose(m.hands["right"][0], [-0.3, 0.4, 1.1], atol=1e-6)
    np.testing.assert_allclose(m.hands["right"][-1] - m.hands["right"][0], [0, 0.49, 0], atol=1e-6)
    np.testing.assert_allclose(m.forward[0], [0, 1, 0], atol=1e-6)  # the head's local -z
    import bvhio

    from hair.importers.bvh import write_bvh

    write_bvh(tmp_path / "b.bvh", bvhio.readAsBvh(str(tmp_path / "a.bvh")))
    again = read_bvh(tmp_path / "b.bvh", hands={"right": "right_hand"})
    np.testing.assert_allclose(again.hands["right"], m.hands["right"], atol=1e-6)
    np.testing.assert_allclose(again.forward, m.forward, atol=1e-6)


def test_a_broken_bvh_file_is_named(tmp_path):
    _write_bvh(tmp_path / "t.bvh", truncate=True)
    with pytest.raises(TraceFormatError, match=r"t.bvh: line \d+: 49 frames, the header says 50"):
        read_bvh(tmp_path / "t.bvh")
    (tmp_path / "x.bvh").write_text("Objects\n100\n")
    with pytest.raises(TraceFormatError, match="line 1: not a BVH file"):
        read_bvh(tmp_path / "x.bvh")
    _write_bvh(tmp_path / "a.bvh")
    with pytest.raises(TraceFormatError, match=r"no joint 'left_hand'; joints: \['head', 'hip', 'right_hand'\]"):
        read_bvh(tmp_path / "a.bvh", hands={"left": "left_hand"})  # a hand named must be there


def _cmu_style(text: str, factor: float) -> str:
    """The test BVH with CMU's joint names, its lengths multiplied by ``factor`` (1/10: centimetres)."""
    for a, b in (("ROOT hip", "ROOT Hips"), ("JOINT head", "JOINT Head"), ("JOINT right_hand", "JOINT RightHand")):
        text = text.replace(a, b)
    out = []
    for line in text.splitlines():
        cells = line.split()
        if cells and cells[0] == "OFFSET":
            line = "OFFSET " + " ".join(f"{float(c) * factor:g}" for c in cells[1:])
        elif cells and cells[0].lstrip("-").replace(".", "").isdigit() and len(cells) == 12:
            line = " ".join(f"{float(c) * factor:g}" if i < 3 else c for i, c in enumerate(cells))
        out.append(line)
    return "\n".join(out) + "\n"


def test_a_bvh_in_centimetres_with_cmu_joint_names_imports_with_the_defaults(tmp_path, capsys):
    _write_bvh(tmp_path / "mm.bvh")
    (tmp_path / "cm.bvh").write_text(_cmu_style((tmp_path / "mm.bvh").read_text(), 0.1))
    mm = read_bvh(tmp_path / "mm.bvh", hands={"right": "right_hand"})
    cm = read_bvh(tmp_path / "cm.bvh", hands={"right": "right_hand"})  # finds RightHand, reads centimetres
    assert mm.unit.startswith("millimetres") and cm.unit.startswith("centimetres")
    np.testing.assert_allclose(cm.hands["right"], mm.hands["right"], atol=1e-6)  # bvhio computes in float32
    np.testing.assert_allclose(cm.head, mm.head, atol=1e-6)
    inches = read_bvh(tmp_path / "cm.bvh", hands={"right": "RightHand"}, scale=0.0254)  # a unit given is kept
    np.testing.assert_allclose(inches.hands["right"], mm.hands["right"] * 2.54, atol=1e-6)
    # Centimetres read as millimetres: a worker ten times too small, whose rests make no goal; the warning
    # comes first and says why.
    assert main(["import", "bvh", str(tmp_path / "cm.bvh"), "-o", str(tmp_path / "s"), "--left=",
                 "--scale", "0.001"]) == 2
    err = capsys.readouterr().err
    assert "head-hand distance is a median 0.064 m, a person's is about 0.65 m: is the unit right?" in err
    assert err.index("warning") < err.index("no goal found") and not (tmp_path / "s").exists()


def test_with_no_hand_named_the_hands_the_file_has_are_read(tmp_path, capsys):
    _write_bvh(tmp_path / "a.bvh")  # a right hand only
    assert set(read_bvh(tmp_path / "a.bvh").hands) == {"right"}
    (tmp_path / "x.bvh").write_text((tmp_path / "a.bvh").read_text().replace("right_hand", "wrist"))
    with pytest.raises(TraceFormatError, match=r"x.bvh: no hand joint \(looked for right_hand and left_hand.*"
                                               r"joints: \['head', 'hip', 'wrist'\]; name one with --right"):
        read_bvh(tmp_path / "x.bvh")
    assert main(["import", "bvh", str(tmp_path / "x.bvh"), "-o", str(tmp_path / "s")]) == 2
    assert "name one with --right or --left" in capsys.readouterr().err
    _write_vicon(tmp_path / "v.csv")
    assert set(read_vicon(tmp_path / "v.csv").hands) == {"right", "left"}


@pytest.mark.parametrize(("argv", "hands"), [([], None), (["--left="], {"right": "right_hand"}),
                                             (["--right", "RHand"], {"right": "RHand", "left": "left_hand"})])
def test_the_hands_flags_name_hands_and_keep_the_other_default(argv, hands):
    import argparse

    from hair.importers.command import _hands, add_import_parser

    parser = argparse.ArgumentParser()
    add_import_parser(parser.add_subparsers())
    assert _hands(parser.parse_args(["import", "bvh", "f.bvh", "-o", "s", *argv])) == hands


@pytest.mark.parametrize(("name", "found"), [("right_hand", "mixamorig:RightHand"), ("RightHand", "R_Hand"),
                                              ("right_hand", "HandRight"), ("head", "Head")])
def test_joint_names_are_matched_by_their_words(name, found):
    assert match_name(name, ["Hips", found, "LeftHandThumb1", "RightHandEnd"], "joint", "f.bvh") == found


def test_a_joint_name_that_matches_two_or_none_is_an_error_listing_those_there():
    with pytest.raises(TraceFormatError, match=r"f.bvh: joint 'right_hand' is ambiguous: \['RightHand', 'R_Hand'\]"):
        match_name("right_hand", ["RightHand", "R_Hand"], "joint", "f.bvh")
    with pytest.raises(TraceFormatError, match=r"f.bvh: no joint 'right_hand'; joints: \['LeftHand', 'RightWrist'\]"):
        match_name("right_hand", ["RightWrist", "LeftHand"], "joint", "f.bvh")


def test_a_unit_is_the_one_that_gives_a_skeleton_a_body_s_reach():
    for factor, unit in ((1.0, "metres"), (100.0, "centimetres"), (1000.0, "millimetres"), (1 / 0.0254, "inches"),
                         (0.45 / 0.0254, "CMU's ASF units (1/0.45 inch)")):
        for reach in (0.76, 1.05):  # an upper body (root to hand), a whole one (hips to toe)
            assert unit_for(reach * factor, SKELETON_REACH_M, "f.bvh")[1] == unit
    with pytest.raises(TraceFormatError, match="f.bvh: the skeleton has no size"):
        unit_for(0.0, SKELETON_REACH_M, "f.bvh")


def test_a_recording_without_a_head_is_checked_by_the_hands_spread():
    t, p = _hand_path(30.0)
    assert size_warning(Motion("x", t, None, None, {"right": p})) is None
    assert "hand spread is a median 0.000272 m" in size_warning(Motion("x", t, None, None, {"right": p / 1000}))


def _write_bag(path: Path, version: int = 2) -> None:
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE if version == 2 else Stores.ROS1_NOETIC)
    t = store.types
    pose_t, tf_t, array_t = "geometry_msgs/msg/PoseStamped", "tf2_msgs/msg/TFMessage", "geometry_msgs/msg/PoseArray"

    def stamp(ns: int):
        return t["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)

    def header(ns: int):
        kw = {"seq": 0} if version == 1 else {}
        return t["std_msgs/msg/Header"](stamp=stamp(ns), frame_id="world", **kw)

    quat = t["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.7071068, w=0.7071068)  # +x turned onto +y
    if version == 2:
        from rosbags.rosbag2 import Writer

        writer, ser = Writer(path, version=8), store.serialize_cdr
    else:
        from rosbags.rosbag1 import Writer

        writer, ser = Writer(path), store.serialize_ros1
    with writer:
        kw = {"typestore": store}
        head = writer.add_connection("/hmd/pose", pose_t, **kw)
        hand = writer.add_connection("/tf" if version == 2 else "/hands", tf_t if version == 2 else array_t, **kw)
        for i in range(30):
            ns = 10**9 + i * 10**9 // 30
            pose = t["geometry_msgs/msg/Pose"](position=t["geometry_msgs/msg/Point"](x=0.0, y=0.0, z=1.5),
                                              orientation=quat)
            writer.write(head, ns, ser(t[pose_t](header=header(ns), pose=pose), pose_t))
            tr = t["geometry_msgs/msg/Transform"](translation=t["geometry_msgs/msg/Vector3"](x=0.01 * i, y=0.3, z=0.9),
                                                  rotation=quat)
            if version == 2:  # the hand as a TF frame
                msg = t[tf_t](transforms=[t["geometry_msgs/msg/TransformStamped"](header=header(ns), child_frame_id="hand_r",
                                                                                  transform=tr)])
            else:  # the hands as a PoseArray (left, right)
                right = t["geometry_msgs/msg/Pose"](position=t["geometry_msgs/msg/Point"](x=0.01 * i, y=0.3, z=0.9),
                                                    orientation=quat)
                msg = t[array_t](header=header(ns), poses=[pose, right])
            writer.write(hand, ns, ser(msg, tf_t if version == 2 else array_t))


@pytest.mark.slow
@pytest.mark.parametrize("version", [1, 2])
def test_a_ros_bag_reads_the_head_topic_and_a_tf_hand(tmp_path, version):
    path = tmp_path / ("b.bag" if version == 1 else "b")
    _write_bag(path, version)
    m = read_rosbag(path, head="/hmd/pose", hands={"right": "tf:hand_r" if version == 2 else "/hands[1]"})
    assert m.t.size == 30 and m.t[0] == 0.0 and m.t[1] == pytest.approx(1 / 30, abs=1e-6)
    np.testing.assert_allclose(m.forward[0], [0, 1, 0], atol=1e-6)
    np.testing.assert_allclose(m.hands["right"][10], [0.1, 0.3, 0.9], atol=1e-6)
    other = "/tf" if version == 2 else "/hands"
    topics = ", ".join(repr(x) for x in sorted(["/hmd/pose", other]))
    with pytest.raises(TraceFormatError, match=rf"no topic '/hand' for '/hand'; topics: \[{topics}\]"):
        read_rosbag(path, head="/hmd/pose", hands={"right": "/hand"})
    with pytest.raises(TraceFormatError, match="has 0 pose" if version == 2 else "no topic '/tf'"):
        read_rosbag(path, head=None, hands={"right": "tf:nowhere"})


def test_frame_change_turns_y_up_into_z_up():
    m = Motion("x", np.array([0.0, 1.0]), None, None, {"right": np.array([[1.0, 2.0, 3.0]] * 2)})
    np.testing.assert_allclose(frame_change(m, "y", 0.5).hands["right"][0], [0.5, -1.5, 1.0])
    with pytest.raises(InvalidInputError, match="up must be one of"):
        frame_change(m, "x")


@pytest.mark.slow
@pytest.mark.skipif(not REAL.is_dir(), reason="no real recordings ($HAIR_RECORDINGS or ../shared/data; docs/real_motion.md says how to get them)")
def test_the_real_vicon_recordings_import_with_the_measured_head_axis(tmp_path):
    from hair.importers.vicon import fit_head_axes

    files = sorted((REAL / "CollaborativeStacking").glob("*.csv"))
    fits = fit_head_axes(files[:4])
    assert fits[0]["convention"] in ("xyz", "xzy", "YXZ") and fits[0]["median_deg"] < 30
    m = read_vicon(files[0])
    assert 0.8 < np.nanmedian(m.head[:, 2]) < 1.0  # the head segment is z up, in metres
    goals, reaches = import_sessions([(f.stem, read_vicon(f, hands={"right": "right_hand"})) for f in files],
                                     tmp_path / "s", SessionOptions(rate=20))
    assert len(goals) >= 4 and sum(map(len, reaches.values())) >= 10
    for f in files:
        if reaches[f.stem]:
            assert [r.truth for r in load_session(tmp_path / "s" / f.stem)] == [r.goal for r in reaches[f.stem]]


@pytest.mark.slow
@pytest.mark.skipif(not REAL.is_dir(), reason="no real recordings ($HAIR_RECORDINGS or ../shared/data; docs/real_motion.md says how to get them)")
def test_the_real_bvh_files_are_read_in_millimetres_with_the_same_motion_as_their_csv():
    bvh = read_bvh(REAL / "CollaborativeStacking" / "0.bvh")
    assert bvh.unit.startswith("millimetres") and size_warning(bvh) is None
    given = read_bvh(REAL / "CollaborativeStacking" / "0.bvh", scale=0.001)
    np.testing.assert_allclose(bvh.hands["right"], given.hands["right"])
    assert size_warning(read_vicon(REAL / "CollaborativeStacking" / "0.csv")) is None


def test_the_at_goal_evidence_names_no_goal_for_a_hand_resting_between_two():
    from hair.estimation import GoalEstimator
    from hair.types import Goal, Observation

    goals = [Goal("a", [0.5, 0.0, 0.8]), Goal("b", [0.5, 0.13, 0.8])]
    between = [0.5, 0.055, 0.8]  # 5.5 cm from a, 7.5 cm from b: within near_m of both
    for ratio, named in ((1.0, True), (0.6, False)):
        est = GoalEstimator(goals, preset="hair", near_ratio=ratio)
        for k in range(60):
            e = est.update(Observation(t=k / 30, hand=between))
        assert (e.state == "a") is named, (ratio, e.state, e.probs)
    est = GoalEstimator(goals, preset="hair", near_ratio=0.6)
    for k in range(60):  # resting 4 cm from a (8.6 from b) names a
        e = est.update(Observation(t=k / 30, hand=[0.5, 0.04, 0.8]))
    assert e.state == "a"


def test_a_higher_stop_speed_ends_a_reach_where_a_real_hand_only_slows_down():
    from hair.bench.labels import label_reaches
    from hair.types import Goal, Observation

    goals = [Goal("a", [0.3, 0.0, 0.8]), Goal("b", [0.6, 0.0, 0.8])]
    t = np.arange(0, 3, 1 / 30)
    # Home -> a at up to 0.6 m/s, slowing to 7 cm/s past a (never stopping), on to b, rest.
    x = np.interp(t, [0, 0.5, 1.0, 1.3, 1.8, 3], [0.0, 0.0, 0.3, 0.321, 0.6, 0.6])
    obs = [Observation(t=float(a), hand=[float(b), 0.0, 0.8]) for a, b in zip(t, x)]
    assert [r.goal for r in label_reaches(obs, goals)] == ["b"]
    assert [r.goal for r in label_reaches(obs, goals, stop_speed=0.1)] == ["a", "b"]
    with pytest.raises(InvalidInputError, match="stop_speed must not exceed speed_on"):
        label_reaches(obs, goals, stop_speed=0.2)


def test_a_head_pointing_between_goals_is_read_as_no_gaze_and_one_facing_away_still_counts():
    from hair.estimation import GoalEstimator
    from hair.types import Goal, Observation

    goals = [Goal("a", [0.5, 0.1, 0.8]), Goal("b", [0.5, -0.1, 0.8])]
    head = np.array([0.0, 0.0, 1.4])
    off = np.array([0.5, 0.4, 0.8]) - head  # 25 degrees and more from both goals, within 90 of them
    away = np.array([-1.0, 0.0, 0.0])
    est = GoalEstimator(goals, preset="hair")
    assert est._off_goals(Observation(t=0.0, hand=None, head=head, gaze=off))
    assert not est._off_goals(Observation(t=0.0, hand=None, head=head, gaze=away))
    assert not est._off_goals(Observation(t=0.0, hand=None, head=head, gaze=goals[0].position - head))
    # The reach to b with the head 25 degrees off ends on b, as without gaze; with the gate off it does not.
    path = [np.array([0.1, 0.0, 0.8]) + (goals[1].position - [0.1, 0.0, 0.8]) * s for s in np.linspace(0, 1, 30)]
    path += [goals[1].position + [0.0, 0.03, 0.0]] * 30
    for gate, expected in ((0.17, "b"), (0.0, None)):
        est = GoalEstimator(goals, preset="hair", gaze_off_goals=gate)
        states = [est.update(Observation(t=k / 30, hand=p, head=head, gaze=off)).state for k, p in enumerate(path)]
        assert (states[-1] == "b") is (expected == "b"), (gate, states[-1])


@pytest.mark.slow
def test_bench_quality_reports_sessions_and_suite_by_source_and_pooled(tmp_path, capsys):
    _write_vicon(tmp_path / "a.csv")
    assert main(["import", "vicon", str(tmp_path / "a.csv"), "-o", str(tmp_path / "s"), "--rate", "30",
                 "--left", ""]) == 0
    capsys.readouterr()
    assert main(["bench", "quality", "--sessions", str(tmp_path / "s"), "--suite", "--n", "40", "--split", "all",
                 "--estimators", "hair,nearest_goal", "--out", str(tmp_path / "bq"), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "and the reach suite, pooled and by source" in out
    by_source = out.split("\nby source")[1].split("\n\n")[0]
    assert "suite (measured human)" in by_source and "s" in by_source.split("\n")[1].split()
    rows = (tmp_path / "bq" / "quality_sessions_and_all.csv").read_text()
    assert "suite (measured human)" in rows
