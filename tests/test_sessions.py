"""Recorded sessions in the quality benchmark: a run folder is a session, scored as the run scored it."""

import csv
import json

import numpy as np
import pytest

from hair.bench.labels import label_reaches
from hair.bench.quality import ESTIMATORS
from hair.bench.sessions import load_session, load_sessions
from hair.cli import main
from hair.errors import InvalidInputError, TraceFormatError
from hair.estimation.metrics import lock_fraction, wrong_commit
from hair.formats.trace import (
    LabelledReach,
    read_goals,
    read_reaches,
    read_trace,
    write_reaches,
)
from hair.runner import run_scenario, write_run
from hair.scenario import load_scenario
from hair.sim.layout import load_layout
from hair.types import Goal, Observation


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    """paper_test1 with the paper preset, written as a run folder."""
    out = tmp_path_factory.mktemp("paper_test1")
    result = run_scenario(load_scenario("paper_test1"), seed=0, preset="paper", record=False)
    write_run(result, out)
    return out, result.summary


def test_a_run_folder_is_a_session_with_the_scripted_reaches_and_goal_points(session):
    out, summary = session
    reaches = read_reaches(out / "reaches.csv")
    assert [r.goal for r in reaches] == ["cylinder", "cube", "sphere"]
    assert [(r.t_start, r.t_end) for r in reaches] == [(s["t_start"], s["t_end"]) for s in summary["reaches"]]
    layout = {g.id: g.position for g in load_layout("paper_arc").goals}
    for goal in read_goals(out / "goals.json"):
        np.testing.assert_allclose(goal.position, layout[goal.id], atol=1e-6)


def test_scoring_a_session_gives_what_the_run_measured(session):
    """The benchmark replays the recorded trace over the whole session and scores each reach's samples:
    the paper preset's final estimate, lock fraction and wrong commit per reach are the run's own."""
    out, summary = session
    reaches = load_session(out)
    assert [r.truth for r in reaches] == ["cylinder", "cube", "sphere"]
    assert all(r.condition.groups() == {"source": out.parent.name, "session": out.name, "gaze": "gaze"} for r in reaches)
    for reach, scored in zip(reaches, summary["reaches"]):
        states = ESTIMATORS["paper"].states(reach)[None]
        assert states[-1] == scored["final_estimate"]
        assert wrong_commit(states, reach.truth) == scored["wrong_commit"]
        assert lock_fraction(states, reach.truth) == pytest.approx(scored["lock_fraction"], abs=0.02)
    # Not every reach of the paper preset locks at once, so the comparison above is not trivially 0 = 0.
    assert max(s["lock_fraction"] for s in summary["reaches"]) > 0.05


@pytest.mark.slow
def test_hair_bench_quality_on_sessions_writes_its_table(session, tmp_path, capsys):
    out, summary = session
    assert main(["bench", "quality", "--sessions", str(out), "--estimators", "hair,paper,gaze_only",
                 "--out", str(tmp_path), "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "3 reaches of 1 session folder" in printed and "by session" in printed
    # The head-to-head says which differences three reaches can tell from chance: none (no verdict starred).
    lines = [line for line in printed.splitlines() if line.strip().startswith("vs ")]
    assert any(line.strip().startswith("vs paper") for line in lines) and "paired-bootstrap" in printed
    assert all("*" not in line.split("->")[0] for line in lines)
    with open(tmp_path / "quality_sessions_verdicts.csv") as fh:
        verdicts = list(csv.DictReader(fh))
    assert {(v["against"], v["measure"]) for v in verdicts} >= {("paper", "final_accuracy"), ("paper", "wrong_commits")}
    for v in verdicts:  # each verdict's interval holds its difference; none is significant on three reaches
        assert float(v["interval_low"]) <= float(v["hair"]) - float(v["other"]) <= float(v["interval_high"])
        assert v["significant"] == "False"
    with open(tmp_path / "quality_sessions.csv") as fh:
        rows = {(r["estimator"], r["group"]): r for r in csv.DictReader(fh)}
    assert float(rows[("hair", "all")]["final_accuracy"]) == 1.0
    assert rows[("paper", out.name)]["reaches"] == "3"
    with open(tmp_path / "quality_sessions_reaches.csv") as fh:
        per_reach = [r for r in csv.DictReader(fh) if r["estimator"] == "paper"]
    assert [r["truth"] for r in per_reach] == ["cylinder", "cube", "sphere"]
    assert [float(r["t_start"]) for r in per_reach] == [s["t_onset"] for s in summary["reaches"]]
    assert [r["final"] for r in per_reach] == [s["final_estimate"] for s in summary["reaches"]]
    from PIL import Image

    for name in ("quality_sessions.png", "quality_sessions_tradeoff.png"):
        with Image.open(tmp_path / name) as image:
            assert image.size[0] > 500 and image.size[1] > 300


def test_reaches_files_round_trip_and_reject_bad_rows(tmp_path):
    path = write_reaches(tmp_path / "reaches.csv", [LabelledReach(0.5, 1.25, "cube"), LabelledReach(2.0, 3.0, "sphere")])
    assert read_reaches(path) == [LabelledReach(0.5, 1.25, "cube"), LabelledReach(2.0, 3.0, "sphere")]
    # A spreadsheet's export: a byte-order mark and CRLF line ends.
    exported = tmp_path / "exported.csv"
    exported.write_bytes(b"\xef\xbb\xbft_start,t_end,goal\r\n0.5,1.25,cube\r\n")
    assert read_reaches(exported) == [LabelledReach(0.5, 1.25, "cube")]
    cases = {
        "t_start,t_end\n": "the first line must be the header t_start,t_end,goal",
        "t_start,t_end,goal\n# a comment\n0.5,abc,cube\n": r"line 3: t_start and t_end must be numbers, got '0.5', 'abc'",
        "t_start,t_end,goal\n1.0,0.5,cube\n": r"line 2: need finite t_start < t_end, got t_start=1.0, t_end=0.5",
        "t_start,t_end,goal\n0.1,0.5\n": r"line 2: expected 3 cells",
        "t_start,t_end,goal\n0.1,0.5, \n": r"line 2: goal is empty",
    }
    for text, message in cases.items():
        path.write_text(text)
        with pytest.raises(TraceFormatError, match=message):
            read_reaches(path)
    with pytest.raises(TraceFormatError, match="cannot read reaches file .*missing.csv: No such file"):
        read_reaches(tmp_path / "missing.csv")


def test_a_broken_session_names_what_is_wrong(session, tmp_path):
    out, _ = session
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "trace.csv").write_bytes((out / "trace.csv").read_bytes())
    (broken / "goals.json").write_bytes((out / "goals.json").read_bytes())
    write_reaches(broken / "reaches.csv", [LabelledReach(0.5, 1.0, "mug")])
    with pytest.raises(TraceFormatError, match=r"reach 1 \(0.5-1 s\): unknown goal 'mug'; goals: \['cylinder'"):
        load_session(broken)
    write_reaches(broken / "reaches.csv", [LabelledReach(50.0, 51.0, "cube")])
    with pytest.raises(TraceFormatError, match=r"no trace sample in it \(the trace spans 0-"):
        load_session(broken)
    (broken / "goals.json").unlink()
    with pytest.raises(TraceFormatError, match="has no goals.json or goals.toml"):
        load_session(broken)
    with pytest.raises(TraceFormatError, match="is not a folder"):
        load_session(tmp_path / "nowhere")
    with pytest.raises(InvalidInputError, match="at least one session folder"):
        load_sessions([])
    empty = tmp_path / "empty"
    empty.mkdir()
    for name in ("trace.csv", "goals.json"):
        (empty / name).write_bytes((out / name).read_bytes())
    write_reaches(empty / "reaches.csv", [])
    with pytest.raises(InvalidInputError, match="hold no labelled reach"):
        load_sessions([empty])
    assert json.loads((out / "goals.json").read_text())["goals"][0]["id"] == "cylinder"


def test_hair_estimate_scores_a_replay_against_its_reaches(session, tmp_path, capsys):
    """`hair estimate --reaches` prints each labelled reach's figures: replaying the paper preset's run
    gives the run's own (the trace is written to 6 decimals, so the lock fraction to within 0.02)."""
    out, summary = session
    args = ["estimate", str(out / "trace.csv"), "--goals", str(out / "goals.json"), "--preset", "paper"]
    assert main(args + ["--reaches", str(out / "reaches.csv")]) == 0
    printed = capsys.readouterr().out
    lines = [ln for ln in printed.splitlines() if " s  " in ln and " lock " in ln]
    assert len(lines) == 3
    for line, scored in zip(lines, summary["reaches"]):
        assert f" {scored['goal']} " in line and f"final {scored['final_estimate']} " in line
        assert float(line.split("lock ")[1].split()[0]) == pytest.approx(scored["lock_fraction"], abs=0.02)
        assert ("WRONG COMMIT" in line) == scored["wrong_commit"]
    assert "3 reaches: final accuracy 1.000" in printed
    bad = write_reaches(tmp_path / "bad.csv", [LabelledReach(0.5, 1.0, "mug")])
    assert main(args + ["--reaches", str(bad)]) == 2
    assert "unknown goal(s) ['mug']" in capsys.readouterr().err
    assert main(["estimate", "-", "--goals", str(out / "goals.json"), "--reaches", str(bad)]) == 2
    assert "not a live stream" in capsys.readouterr().err


def test_reaches_labelled_from_the_hand_motion_match_the_script(session):
    """A recording without a task log: the reaches found from the hand's motion are the scripted ones,
    the goal the hand came to rest at, starting and ending within 0.16 s of the script (a minimum-jerk
    reach sets off and arrives slowly, so where the motion "starts" depends on a speed threshold)."""
    out, _ = session
    found = label_reaches(read_trace(out / "trace.csv"), read_goals(out / "goals.json"))
    scripted = read_reaches(out / "reaches.csv")
    assert [r.goal for r in found] == [r.goal for r in scripted] == ["cylinder", "cube", "sphere"]
    for a, b in zip(found, scripted):
        assert abs(a.t_start - b.t_start) <= 0.16 and abs(a.t_end - b.t_end) <= 0.16


def test_labelling_spans_tracking_losses_and_skips_motions_that_end_at_no_goal():
    goals = [Goal("a", [0.6, 0.2, 0.8]), Goal("b", [0.6, -0.2, 0.8])]
    rest, off = np.array([0.2, 0.0, 0.8]), np.array([0.4, 0.0, 1.1])  # off: 20 cm and more from both goals

    def move(p0, p1, t0, duration=1.0, rate=60.0):
        s = np.linspace(0.0, 1.0, int(duration * rate) + 1)[1:]
        s = s ** 3 * (10 - 15 * s + 6 * s * s)
        return [Observation(t0 + k / rate, p0 + x * (p1 - p0)) for k, x in enumerate(s, 1)]

    def hold(p, t0, duration=0.5, rate=60.0):
        return [Observation(t0 + k / rate, p) for k in range(1, int(duration * rate) + 1)]

    trace = [Observation(0.0, rest)] + hold(rest, 0.0) + move(rest, off, 0.5) + hold(off, 1.5)
    trace += move(off, goals[1].position, 2.0) + hold(goals[1].position, 3.0)
    # Hand tracking lost for 0.4 s in the middle of the second motion.
    trace = [o if not 2.3 < o.t < 2.7 else Observation(o.t, None) for o in trace]
    found = label_reaches(trace, goals)
    assert [r.goal for r in found] == ["b"]
    assert 2.0 <= found[0].t_start < 2.3 and 2.8 < found[0].t_end <= 3.05
    with pytest.raises(InvalidInputError, match="near_m"):
        label_reaches(trace, goals, near_m=0.0)
    with pytest.raises(InvalidInputError, match="distinct ids"):
        label_reaches(trace, [goals[0], goals[0]])
    assert label_reaches([Observation(0.0, None)], goals) == []


def test_hair_label_writes_a_reaches_file_a_session_reads(session, tmp_path, capsys):
    out, _ = session
    folder = tmp_path / "recording"
    folder.mkdir()
    for name in ("trace.csv", "goals.json"):
        (folder / name).write_bytes((out / name).read_bytes())
    assert main(["label", str(folder / "trace.csv"), "--goals", str(folder / "goals.json"),
                 "-o", str(folder / "reaches.csv")]) == 0
    assert "3 reaches" in capsys.readouterr().out
    assert [r.truth for r in load_session(folder)] == ["cylinder", "cube", "sphere"]


def test_a_folder_of_sessions_stands_for_the_sessions_in_it(session, tmp_path):
    import shutil

    from hair.bench.sessions import session_folders

    out, _ = session
    for name in ("b", "a"):
        shutil.copytree(out, tmp_path / "cell" / name)
    assert [p.name for p in session_folders([tmp_path / "cell"])] == ["a", "b"]
    reaches = load_sessions([tmp_path / "cell"])
    assert len(reaches) == 6 and {r.condition.groups()["source"] for r in reaches} == {"cell"}


def test_trials_cut_each_reach_out_of_its_session(tmp_path):
    from hair.bench.sessions import trials
    from hair.errors import InvalidInputError
    from hair.runner import run_scenario
    from hair.scenario import load_scenario

    out = tmp_path / "run"
    run_scenario(load_scenario("paper_test1"), out=out, record=False)
    whole = load_session(out)
    cut = trials(whole, 0.3)
    assert len(cut) == len(whole) == 3
    for w, c in zip(whole, cut):
        t0 = w.observations[w.start].t
        assert c.observations[c.start].t == t0 and c.observations[-1].t == w.observations[w.end - 1].t
        assert c.observations[0].t >= t0 - 0.3 - 1e-9 and c.end is None
    with pytest.raises(InvalidInputError, match="lead_s must be a finite time"):
        trials(whole, -1.0)


def test_a_folder_of_session_folders_at_any_depth_is_read(tmp_path):
    """tools/bench_real.py writes its sessions two folders deep (runs/real/SOURCE/SESSION): --sessions
    runs/real finds them all."""
    from helpers import arc_goals, write_reach_session

    from hair.bench.sessions import load_sessions, session_folders

    for source, name in (("a", "0"), ("a", "1"), ("b", "0")):
        write_reach_session(tmp_path / "real" / source / name, arc_goals(3), 2, seed=len(name))
    assert [p.relative_to(tmp_path).as_posix() for p in session_folders([tmp_path / "real"])] == [
        "real/a/0", "real/a/1", "real/b/0"]
    assert len(load_sessions([tmp_path / "real"])) == 6
