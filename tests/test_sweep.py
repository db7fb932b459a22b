"""hair sweep: specs and their errors, a small grid on the process pool (and on Ray where it is
installed), resuming, failed runs and dead workers in the table, the parameter-study figures."""

import importlib.util
import json
import textwrap
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from hair.cli import main
from hair.errors import InvalidInputError, UnknownNameError
from hair.sweep import SweepSpec, load_spec, parse_grid, run_sweep

SCENARIO = "tracking_loss"  # 2.9 s simulated: the shortest with reaches


def _spec(**grid) -> SweepSpec:
    return SweepSpec("t", (SCENARIO,), {k: tuple(v) for k, v in grid.items()} or {"alpha": (0.2, 0.3)}, (0, 1))


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    return out, run_sweep(_spec(), out, jobs=2)


@pytest.mark.slow
def test_every_combination_runs_into_its_own_folder_and_one_table(swept):
    out, rows = swept
    assert [r["run"] for r in rows] == [f"{SCENARIO}/alpha={a}/seed={s}" for a in (0.2, 0.3) for s in (0, 1)]
    assert all(r["status"] == "ok" for r in rows)
    for r in rows:
        folder = out / r["run"]
        assert {"summary.json", "estimates.csv", "trace.csv", "result.json"} <= {p.name for p in folder.iterdir()}
        assert not (folder / "recording.rrd").exists()  # recordings off unless asked
        assert json.loads((folder / "summary.json").read_text())["estimator"]["alpha"] == r["alpha"]
    table = pq.read_table(out / "results.parquet").to_pylist()
    assert [t["run"] for t in table] == [r["run"] for r in rows]
    assert {"alpha", "seed", "time_in_state_s.unknown", "leading_goal_switches", "metrics.final_accuracy",
            "real_time_factor"} <= set(table[0])
    header = (out / "results.csv").read_text().splitlines()[0].split(",")
    assert header == list(table[0])


@pytest.mark.slow
def test_seeded_runs_give_the_same_row_whatever_the_pool(swept, tmp_path):
    _out, rows = swept
    again = run_sweep(_spec(), tmp_path, jobs=1)
    drop = {"wall_time_s", "real_time_factor", "run_wall_s", "run_s", "worker_pid", "worker_rss_mb"}
    assert [{k: v for k, v in r.items() if k not in drop and not k.startswith("timing_s")} for r in again] == \
           [{k: v for k, v in r.items() if k not in drop and not k.startswith("timing_s")} for r in rows]


def test_a_rerun_runs_only_what_is_missing(swept):
    out, rows = swept
    stamps = {r["run"]: (out / r["run"] / "result.json").stat().st_mtime_ns for r in rows}
    (out / rows[1]["run"] / "result.json").unlink()
    again = run_sweep(_spec(), out, jobs=2)
    assert [r["run"] for r in again] == [r["run"] for r in rows]
    for r in rows:
        now = (out / r["run"] / "result.json").stat().st_mtime_ns
        assert (now == stamps[r["run"]]) == (r["run"] != rows[1]["run"])


def _scenarios(tmp_path, body: str) -> str:
    """A scenario folder holding tracking_loss and one more scenario ``bad`` whose script first runs
    ``body`` (lines of Python)."""
    from hair.scenario import scenario_dir

    folder = tmp_path / "scenarios"
    folder.mkdir()
    (folder / f"{SCENARIO}.py").write_text((scenario_dir() / f"{SCENARIO}.py").read_text())
    lines = ['"""A scenario that misbehaves in its script."""', "import os", "import signal",
             "from hair.scenario import Scenario", "", "", "def script(s):"]
    lines += ["    " + line for line in textwrap.dedent(body).strip().splitlines()]
    lines += ["    s.hold(0.5)", "", "", 'SCENARIO = Scenario("bad", __doc__, layout="paper_arc", script=script)', ""]
    (folder / "bad.py").write_text("\n".join(lines))
    return str(folder)


def test_a_failing_run_is_reported_and_the_others_finish(tmp_path, monkeypatch):
    monkeypatch.setenv("HAIR_SCENARIOS", _scenarios(tmp_path, "raise RuntimeError('broken script')"))
    rows = run_sweep(SweepSpec("f", (SCENARIO, "bad"), {}, (0,)), tmp_path / "out", jobs=2)
    by = {r["scenario"]: r for r in rows}
    assert by[SCENARIO]["status"] == "ok"
    assert by["bad"]["status"] == "failed" and "broken script" in by["bad"]["error"]
    assert [t["status"] for t in pq.read_table(tmp_path / "out" / "results.parquet").to_pylist()] == ["ok", "failed"]


def test_a_killed_worker_is_retried_and_then_reported_never_lost(tmp_path, monkeypatch):
    marker = tmp_path / "killed_once"
    body = f"""
        if not os.path.exists({str(marker)!r}):
            open({str(marker)!r}, "w").close()
            os.kill(os.getpid(), signal.SIGKILL)
    """
    monkeypatch.setenv("HAIR_SCENARIOS", _scenarios(tmp_path, body))
    rows = run_sweep(SweepSpec("k", ("bad",), {}, (0,)), tmp_path / "once", jobs=1)
    assert marker.exists() and rows[0]["status"] == "ok"  # killed on the first try, done on the second
    (tmp_path / "s2").mkdir()
    monkeypatch.setenv("HAIR_SCENARIOS", _scenarios(tmp_path / "s2", "os.kill(os.getpid(), signal.SIGKILL)"))
    rows = run_sweep(SweepSpec("k", ("bad", SCENARIO), {}, (0,)), tmp_path / "always", jobs=1)
    by = {r["scenario"]: r for r in rows}
    assert by["bad"]["status"] == "failed" and "worker process died" in by["bad"]["error"]
    assert by[SCENARIO]["status"] == "ok"


@pytest.mark.parametrize("text, match", [
    ("scenarios = ['nope']", "unknown scenario 'nope'"),
    ("scenarios = ['paper_test1']\n[grid]\nalfa = [0.1]", "unknown estimator parameter"),
    ("scenarios = ['paper_test1']\n[grid]\nalpha = []", "no values"),
    ("scenarios = ['paper_test1']\n[grid]\nalpha = [-1.0]", "alpha"),
    ("scenarios = ['paper_test1']\n[grid]\nsafety = ['stop']", "have no arm"),
    ("scenarios = ['paper_test1']\nseeds = 'x'", "seeds"),
    ("scenarios = ['paper_test1']\nrecrod = true", "unknown field"),
    ("scenarios = [", "not TOML"),
])
def test_a_bad_spec_is_a_clear_error_before_any_run(tmp_path, text, match):
    path = tmp_path / "spec.toml"
    path.write_text(text)
    with pytest.raises((InvalidInputError, UnknownNameError), match=match):
        load_spec(path)
    assert not (tmp_path / "runs").exists()


def test_the_paper_specs_load_and_flags_make_the_same_sweep():
    from hair.scenario import scenario_dir

    alpha = load_spec(scenario_dir() / "sweeps" / "paper_alpha.toml")
    assert alpha.scenarios == ("paper_test1",) and alpha.seeds == tuple(range(10))
    assert set(alpha.grid) == {"preset", "alpha"} and 0.3 in alpha.grid["alpha"]
    assert len(alpha.runs()) == 2 * len(alpha.grid["alpha"]) * 10
    beta = load_spec(scenario_dir() / "sweeps" / "paper_beta.toml")
    assert 0.05 in beta.grid["beta"]
    assert parse_grid(["preset=paper,hair", "alpha=0.1,0.3"]) == {"preset": ("paper", "hair"), "alpha": (0.1, 0.3)}
    with pytest.raises(InvalidInputError, match="KEY=V1"):
        parse_grid(["alpha"])


def test_the_cli_sweeps_from_flags_and_refuses_bad_ones(tmp_path, capsys):
    out = tmp_path / "cli"
    assert main(["sweep", "--scenario", SCENARIO, "--grid", "beta=0.05", "--seeds", "0", "--jobs", "1",
                 "--out", str(out), "--quiet"]) == 0
    assert "1 of 1 runs ok" in capsys.readouterr().out
    assert main(["sweep", "--scenario", SCENARIO, "--grid", "alpha=", "--out", str(tmp_path / "x")]) == 2
    assert "KEY=V1" in capsys.readouterr().err
    assert main(["sweep", "--scenario", SCENARIO, "--backend", "local", "--address", "1.2.3.4:6379",
                 "--out", str(tmp_path / "y")]) == 2


def test_the_study_figures_are_made_from_the_table(swept, tmp_path):
    from hair.sweep.figures import plot_panels, plot_study, study_table

    out, rows = swept
    table = study_table(rows, "alpha")
    assert [(r["preset"], r["alpha"], r["runs"]) for r in table] == [("hair", 0.2, 2), ("hair", 0.3, 2)]
    assert plot_study(rows, "alpha", tmp_path / "study.png").stat().st_size > 10_000
    assert plot_panels(rows, "alpha", out, tmp_path / "panels.png", preset="hair").stat().st_size > 10_000
    with pytest.raises(InvalidInputError, match="beta"):
        plot_study(rows, "beta", tmp_path / "none.png")


@pytest.mark.slow
@pytest.mark.skipif(importlib.util.find_spec("ray") is None,
                    reason="Ray is an optional extra, not installed here (pip install -e '.[scale]')")
def test_ray_gives_the_same_table_row_for_row(swept, tmp_path):
    _out, rows = swept
    again = run_sweep(_spec(), tmp_path, backend="ray", jobs=2)
    drop = {"wall_time_s", "real_time_factor", "run_wall_s", "run_s", "worker_pid", "worker_rss_mb"}
    assert [{k: v for k, v in r.items() if k not in drop and not k.startswith("timing_s")} for r in again] == \
           [{k: v for k, v in r.items() if k not in drop and not k.startswith("timing_s")} for r in rows]
    with pytest.raises(InvalidInputError, match="cannot reach Ray"):
        run_sweep(_spec(), tmp_path / "far", backend="ray", address="127.0.0.1:1")


def test_flags_cut_a_spec_down_without_editing_it(tmp_path, capsys):
    """`hair sweep SPEC --seeds 0 --grid alpha=0.3 --scenario X`: the spec's other fields, these from the flags."""
    spec = Path(__file__).parents[1] / "scenarios" / "sweeps" / "paper_alpha.toml"
    out = tmp_path / "small"
    assert main(["sweep", str(spec), "--seeds", "0", "--grid", "alpha=0.3", "--preset", "hair", "--scenario", SCENARIO,
                 "--jobs", "1", "--out", str(out), "--quiet"]) == 0
    captured = capsys.readouterr()
    assert "1 of 1 runs ok" in captured.out
    assert "with grid, scenarios, seeds from the flags" in captured.err
