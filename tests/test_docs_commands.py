"""Every `hair ...` command line of README.md and docs/*.md parses with the real argument parser: a flag
renamed or removed, a choice no longer offered, fails here instead of on a user's screen.

Command lines are taken from bash blocks and from inline code that starts with ``hair``; ``[...]`` optional parts and ``...`` are
dropped, placeholders in capitals become 0 (so a typed argument parses), and of alternatives ``a|b|c``
the first is taken. Each line is split at ``&&``, ``|`` and ``;``.
"""

import re
import shlex
from pathlib import Path

import pytest

from hair.cli import build_parser

pytestmark = pytest.mark.docs

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def _candidates(text: str) -> list[tuple[str, bool]]:
    """(line, whole): lines of bash blocks are whole commands; inline code may name a command in part."""
    lines = []
    for block in re.findall(r"```(?:bash|sh|console)?\n(.*?)```", text, flags=re.DOTALL):
        lines += [(ln.strip(), True) for ln in block.splitlines() if "hair " in ln]
    lines += [(span, False) for span in re.findall(r"`([^`\n]+)`", text) if span.startswith("hair ")]
    return lines


def _commands(line: str) -> list[list[str]]:
    line = re.sub(r"\s#.*$", "", line)  # a trailing comment
    while re.search(r"\[[^\[\]]*\]", line):  # optional parts, innermost first: [--left /hands[0]]
        line = re.sub(r"\[[^\[\]]*\]", "", line)
    line = line.replace("...", " ")
    line = re.sub(r"\b(\w+)\|[\w|]+", r"\1", line)  # alternatives vicon|bvh|rosbag: the first
    out = []
    for part in re.split(r"&&|\|\||;|\s\|\s", line):
        try:
            words = shlex.split(part)
        except ValueError:
            continue
        while words and ("=" in words[0] and not words[0].startswith("-")):  # VAR=value before the command
            words = words[1:]
        if words and Path(words[0]).name == "hair" and len(words) > 1:
            out.append([_placeholder(w) for w in words[1:]])
    return out


def _placeholder(word: str) -> str:
    """A placeholder in capitals (INDEX, X,Y,Z,YAW_DEG) as zeros, so a typed argument parses."""
    pieces = word.split(",")
    return ",".join("0" if re.fullmatch(r"[A-Z][A-Z0-9_]*", p) else p for p in pieces)


def _all() -> list[tuple[str, list[str], bool]]:
    found = []
    for page in PAGES:
        for line, whole in _candidates(page.read_text(encoding="utf-8")):
            found += [(f"{page.name}: {line}", argv, whole) for argv in _commands(line)]
    return found


COMMANDS = _all()


PARTIAL = ("the following arguments are required", "expected one argument", "expected at least one argument")
"""What an inline mention of a command may leave out (``hair run`` alone, ``hair bench quality --sessions``):
its required arguments; never a flag or a choice the parser does not know."""


def test_the_docs_hold_command_lines_to_check():
    assert sum(whole for _, _, whole in COMMANDS) >= 10 and len(COMMANDS) >= 100, [c for c, _, _ in COMMANDS]


@pytest.mark.parametrize("where, argv, whole", COMMANDS, ids=[c[:80] for c, _, _ in COMMANDS])
def test_a_documented_command_line_parses(where, argv, whole, capsys):
    try:
        build_parser().parse_args(argv)
    except SystemExit as exc:
        if exc.code:  # --help and --version exit 0
            error = capsys.readouterr().err.strip().splitlines()[-1]
            if whole or not any(p in error for p in PARTIAL):
                pytest.fail(f"{where}\n  does not parse: {error}")


CHEAP = [  # (page, the command as documented), in order: a later one may read what an earlier one wrote
    ("README.md", "hair run paper_test1"),
    ("calibration.md", "hair calibrate trace.csv --goals goals.json -o cell.toml"),
    ("calibration.md", "hair estimate trace.csv --goals goals.json --preset cell.toml"),
]
"""Documented commands cheap enough to run as written, given the data they name (a trace of 16 reaches
and its goals, made here as a user would record them)."""


@pytest.mark.slow
def test_the_cheap_documented_commands_run_as_written(tmp_path):
    import os
    import shutil
    import subprocess
    import sys

    from helpers import arc_goals, write_reach_session

    session = write_reach_session(tmp_path / "recorded", arc_goals(3, spread_deg=40.0), 16)
    for name in ("trace.csv", "goals.json"):
        shutil.copy(session / name, tmp_path / name)
    hair = str(Path(sys.executable).with_name("hair"))
    env = {**os.environ, "HAIR_HOME": str(ROOT), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    for page, command in CHEAP:
        assert any(command in line for line, _ in _candidates((ROOT / ("" if page == "README.md" else "docs")
                                                              / page).read_text())), f"{page} no longer says {command}"
        done = subprocess.run([hair, *shlex.split(command)[1:]], cwd=tmp_path, env=env, capture_output=True,
                              text=True, check=False, timeout=600)
        assert done.returncode == 0, f"{page}: {command}\n{done.stderr[-2000:]}"
    assert (tmp_path / "runs" / "paper_test1" / "recording.rrd").exists() and (tmp_path / "cell.toml").exists()
