"""How long the bundled scenarios' expectations take as tests: every (scenario, preset, seed) of their
``Expect`` as ``hair run ... --expect`` one process after another, then ``pytest --hair scenarios`` in one
process, then with ``-n 2`` (pytest-xdist) on two.

    python tools/bench_regression.py        # writes docs/regression_speed.json
"""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hair.progress import Progress
from hair.scenario import load_scenario, scenario_names


def jobs() -> list[tuple[str, str, int]]:
    out = []
    for name in scenario_names():
        expect = load_scenario(name).expect
        if expect is not None:
            out += [(name, preset, seed) for preset in expect.presets for seed in expect.seeds]
    return out


def one_after_another(todo: list[tuple[str, str, int]]) -> tuple[float, int]:
    hair = str(Path(sys.executable).parent / "hair")
    bar = Progress(len(todo), "runs", "hair run one after another")
    failed = 0
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as d:
        for name, preset, seed in todo:
            cmd = [hair, "run", name, "--no-record", "--quiet", "--expect", "--seed", str(seed), "--preset", preset,
                   "-o", f"{d}/{name}_{preset}_{seed}"]
            failed += subprocess.run(cmd, check=False, capture_output=True, cwd=ROOT).returncode != 0
            bar.update()
    return time.perf_counter() - start, failed


def pytest_hair(*extra: str) -> tuple[float, int]:
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--hair", "scenarios", *extra],
                          check=False, capture_output=True, cwd=ROOT)
    return time.perf_counter() - start, done.returncode


def main() -> None:
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args()
    todo = jobs()
    seq, failed = one_after_another(todo)
    one, rc1 = pytest_hair()
    two, rc2 = pytest_hair("-n", "2")
    out = {"machine": f"{platform.machine()}, Python {platform.python_version()}", "runs": len(todo),
           "hair_run_one_after_another_s": round(seq, 1), "failed": failed,
           "pytest_hair_s": round(one, 1), "pytest_hair_n2_s": round(two, 1), "pytest_exit": [rc1, rc2],
           "pytest_over_hair_run": round(one / seq, 2), "n2_over_pytest": round(two / one, 2)}
    path = ROOT / "docs" / "regression_speed.json"
    path.write_text(json.dumps(out, indent=1) + "\n")
    print(json.dumps(out, indent=1))
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
