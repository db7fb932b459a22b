"""pytest --hair DIR: golden runs as tests, through the package's pytest11 entry point (a user's own
folder of golden runs, checked in a subprocess as a user would run it)."""

import json
import subprocess
import sys

import pytest

from hair.cli import main


@pytest.mark.slow
def test_golden_runs_are_collected_as_tests_and_a_changed_one_fails_readably(tmp_path):
    for name in ("paper_test1", "stop_gesture"):
        assert main(["run", name, "--no-record", "--quiet", "--out", str(tmp_path / name),
                     "--check", str(tmp_path / f"{name}.golden.json"), "--update"]) == 0
    run = [sys.executable, "-m", "pytest", "--hair", str(tmp_path), "-q", "-p", "no:cacheprovider", "--rootdir", str(tmp_path)]
    ok = subprocess.run(run, capture_output=True, text=True, check=False, cwd=tmp_path)
    assert ok.returncode == 0 and "2 passed" in ok.stdout, ok.stdout + ok.stderr
    golden = tmp_path / "paper_test1.golden.json"
    data = json.loads(golden.read_text())
    data["segments"][2][0] += 0.3  # the golden cube segment 0.3 s later than the run's
    golden.write_text(json.dumps(data))
    bad = subprocess.run(run, capture_output=True, text=True, check=False, cwd=tmp_path)
    assert bad.returncode == 1 and "1 failed, 1 passed" in bad.stdout, bad.stdout
    assert "cube segment 3 starts 0.30 s earlier" in bad.stdout
    plain = subprocess.run([*run[:3], str(tmp_path), *run[5:]], capture_output=True, text=True, check=False, cwd=tmp_path)
    assert "no tests ran" in plain.stdout  # without --hair the plugin collects nothing


@pytest.mark.slow
def test_a_users_scenario_folder_is_checked_at_the_seeds_asked_for(tmp_path):
    """pytest --hair DIR/scenarios collects a user's scenario files, one test per preset and seed;
    --hair-seeds checks them at other seeds than the ones they declare."""
    folder = tmp_path / "scenarios"
    folder.mkdir()
    (folder / "my_reach.py").write_text(
        "from hair.regression.expect import Expect\nfrom hair.scenario import Scenario\n\n\n"
        "def script(s):\n    s.hold(0.3)\n    s.reach('cube', duration=1.2).hold(0.6)\n\n\n"
        "SCENARIO = Scenario('my_reach', 'One reach for the cube.', layout='paper_arc', script=script,\n"
        "                    expect=Expect(goals_named=('cube',), final_state='cube'))\n")
    run = [sys.executable, "-m", "pytest", "--hair", str(folder), "-q", "-p", "no:cacheprovider", "--rootdir", str(tmp_path)]
    one = subprocess.run(run, capture_output=True, text=True, check=False, cwd=tmp_path)
    assert one.returncode == 0 and "1 passed" in one.stdout, one.stdout + one.stderr
    three = subprocess.run([*run, "--hair-seeds", "0-2"], capture_output=True, text=True, check=False, cwd=tmp_path)
    assert three.returncode == 0 and "3 passed" in three.stdout, three.stdout + three.stderr


@pytest.mark.slow
def test_the_runs_are_handed_out_longest_first():
    """With -n 2 the last run to start should be a short one: the plugin orders the scenario runs by their
    cost (an arm's run counts three times its length), whatever the files' order."""
    from pathlib import Path

    from hair.regression.pytest_plugin import run_cost
    from hair.scenario import load_scenario

    root = Path(__file__).resolve().parents[1]
    listed = subprocess.run([sys.executable, "-m", "pytest", "--hair", "scenarios", "--co", "-q", "-p", "no:cacheprovider"],
                            capture_output=True, text=True, check=False, cwd=root)
    names = [line.split("::")[1].split("[")[0] for line in listed.stdout.splitlines() if "::" in line]
    assert len(names) >= 30, listed.stdout + listed.stderr
    costs = [run_cost(load_scenario(n)) for n in names]
    assert costs == sorted(costs, reverse=True)
    assert names[0] != min(names)  # not the files' order
