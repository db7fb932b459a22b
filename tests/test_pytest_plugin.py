"""pytest --hair DIR: golden runs as tests, through the package's pytest11 entry point (a user's own
folder of golden runs, checked in a subprocess as a user would run it)."""

import json
import subprocess
import sys

from hair.cli import main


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
