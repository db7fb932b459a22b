"""The house rules a newcomer can rely on: small functions, small modules, the README's front door."""

import ast
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCES = sorted((ROOT / "hair").rglob("*.py"))
MAX_COMPLEXITY = 12
MAX_FUNCTION_LINES = 60  # of code, the docstring not counted
MAX_MODULE_LINES = 410  # "about 400"


def test_no_function_is_too_complex():
    ruff = shutil.which("ruff") or str(Path(sys.executable).with_name("ruff"))
    if not Path(ruff).exists():
        pytest.skip("ruff is not installed (it is in the test extra: pip install -e '.[test]')")
    done = subprocess.run([ruff, "check", "--no-cache", "--select", "C901", "--config",
                           f"lint.mccabe.max-complexity={MAX_COMPLEXITY}", "--output-format", "concise", "hair"],
                          cwd=ROOT, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stdout + done.stderr


@pytest.mark.slow
def test_functions_and_modules_are_short():
    long_functions, long_modules = [], []
    for path in SOURCES:
        text = path.read_text()
        if len(text.splitlines()) > MAX_MODULE_LINES:
            long_modules.append(f"{path.relative_to(ROOT)}: {len(text.splitlines())} lines")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                lines = node.end_lineno - node.lineno + 1
                if ast.get_docstring(node, clean=False) is not None:
                    lines -= node.body[0].end_lineno - node.body[0].lineno + 1
                if lines > MAX_FUNCTION_LINES:
                    long_functions.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name}: {lines} lines")
    assert not long_functions, long_functions
    assert not long_modules, long_modules


def test_the_readme_opens_with_the_two_commands_and_ci_runs_the_second():
    readme = (ROOT / "README.md").read_text()
    block = readme.split("```bash\n", 1)[1].split("```", 1)[0].strip().splitlines()
    assert len(block) == 2
    setup_and_run, setup_and_test = block
    assert setup_and_run.startswith("python3 -m venv .venv && ") and "hair run paper_test" in setup_and_run
    assert setup_and_test.startswith("python3 -m venv .venv && ") and "pytest" in setup_and_test
    assert setup_and_test in (ROOT / ".ci" / "run").read_text()
    assert len(readme.splitlines()) <= 160
