"""The layers are a contract the project checks: import-linter holds them (pyproject's [tool.importlinter]),
fails on a wrong arrow, and deptry holds the declared dependencies against the imported ones."""

import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent


def _tool(name: str) -> str:
    path = shutil.which(name, path=str(BIN)) or shutil.which(name)
    if path is None:
        pytest.skip(f"{name} is not installed (it is in the test extra: pip install -e '.[test]')")
    return path


def _lint(config: Path, cwd: Path, pythonpath: Path | None = None) -> subprocess.CompletedProcess:
    env = None
    if pythonpath is not None:
        import os

        env = {**os.environ, "PYTHONPATH": str(pythonpath)}
    return subprocess.run([_tool("lint-imports"), "--config", str(config), "--no-cache"], cwd=cwd, env=env,
                          capture_output=True, text=True, check=False)


def test_the_layers_hold():
    done = _lint(ROOT / "pyproject.toml", ROOT)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "0 broken" in done.stdout


@pytest.mark.parametrize(("module", "wrong", "contract"), [
    ("estimation/metrics.py", "import hair.sim.workcell", "the estimator needs nothing"),
    ("robot/modes.py", "import hair.sim.layout", "robot imports nothing of the simulator"),
    ("formats/outputs.py", "import hair.runner", "the layers"),
    ("live/stream.py", "import hair.cli", "nothing below the cli imports the cli"),
])
def test_a_wrong_import_breaks_its_contract(tmp_path, module, wrong, contract):
    shutil.copytree(ROOT / "hair", tmp_path / "hair", ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    target = tmp_path / "hair" / module
    target.write_text(target.read_text() + f"\n{wrong}  # deliberately wrong\n")
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]
    (tmp_path / ".importlinter").write_text(_ini(config))
    done = _lint(tmp_path / ".importlinter", tmp_path, pythonpath=tmp_path)
    assert done.returncode != 0, done.stdout
    broken = done.stdout.split("Broken contracts", 1)[-1]
    assert contract in broken and wrong.split()[-1] in broken, done.stdout


def _ini(config: dict) -> str:
    """pyproject's import-linter table as the INI file import-linter also reads."""
    lines = ["[importlinter]", f"root_package = {config['root_package']}",
             f"include_external_packages = {config['include_external_packages']}"]
    for k, contract in enumerate(config["contracts"]):
        lines.append(f"\n[importlinter:contract:{k}]")
        for key, value in contract.items():
            value = "\n    ".join(["", *value]) if isinstance(value, list) else value
            lines.append(f"{key} = {value}")
    return "\n".join(lines) + "\n"


def test_declared_dependencies_are_the_imported_ones():
    done = subprocess.run([_tool("deptry"), "."], cwd=ROOT, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stdout + done.stderr
