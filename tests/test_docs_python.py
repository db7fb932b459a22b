"""Every Python block of README.md and docs/*.md runs: a renamed function, a changed signature or a
stale example fails here. The names a block leaves to the reader (``observations``, ``t``, ``keypoints``,
a policy, the HMD's cloud file ...) are given by :func:`_namespace`; each block runs in a fresh folder."""

import re
from pathlib import Path

import numpy as np
import pytest

from hair.types import Goal, Observation

pytestmark = pytest.mark.docs

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
BLOCKS = [(page.name, k, block) for page in PAGES
          for k, block in enumerate(re.findall(r"```python\n(.*?)```", page.read_text(encoding="utf-8"), flags=re.DOTALL))]


class _Policy:
    """The reader's policy: the `yield` behaviour, made for the environment the block loaded."""

    def __init__(self, space: dict) -> None:
        self.space, self.policy = space, None

    def __call__(self, observation):
        if self.policy is None:
            from hair.env.policies import make_policy

            self.policy = make_policy("yield", self.space["env"])
        return self.policy(observation)


def _cloud(path: Path) -> None:
    """The HMD's cloud of docs/perception.md's block: the arm at home, placed where its guess says, and the
    table top around its base."""
    from plyfile import PlyData, PlyElement

    from hair.robot.surface import arm_surface
    from hair.robot.ur5 import HOME_QPOS

    c, s = np.cos(np.radians(92)), np.sin(np.radians(92))
    rot, at = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]]), np.array([0.82, 0.04, 0.76])
    arm = arm_surface(HOME_QPOS) @ rot.T + at
    grid = np.stack(np.meshgrid(np.linspace(-0.4, 0.4, 60), np.linspace(-0.4, 0.4, 60)), -1).reshape(-1, 2)
    table = np.column_stack([grid + at[:2], np.full(len(grid), 0.76)])
    pts = np.concatenate([arm, table]).astype("f4")
    vertex = np.array([tuple(p) for p in pts], dtype=[("x", "f4"), ("y", "f4"), ("z", "f4")])
    PlyData([PlyElement.describe(vertex, "vertex")]).write(str(path))


def _namespace(tmp_path: Path) -> dict:
    from hair.robot.planning import JointState
    from hair.robot.ur5 import HOME_QPOS

    goals = [Goal("cube", [0.5, 0.0, 0.85]), Goal("sphere", [0.25, -0.43, 0.85])]
    observations = [Observation(k / 60, [0.15 + 0.004 * k, -0.2, 0.95], [0.0, 0.0, 1.5], [1.0, 0.0, -1.0])
                    for k in range(30)]
    keypoints = np.random.default_rng(0).normal(0.0, 0.03, (21, 3)) + [0.4, -0.1, 1.0]
    _cloud(tmp_path / "spatial_map.ply")
    space = {"__doc__": "A cell of my own.", "goals": goals, "observations": observations, "t": 0.5,
             "keypoints": keypoints, "head": np.array([0.0, 0.0, 1.5]), "keypoints_21x3": keypoints,
             "script": lambda s: s.visit(("cylinder", "cube")), "T": np.eye(4), "hmd_position": np.array([0.0, 0.0, 1.5]),
             "hmd_forward": np.array([1.0, 0.0, -0.5]), "state_now": JointState.at_rest(np.array(HOME_QPOS)),
             "q_at_next_sample": np.array(HOME_QPOS)}
    space["policy"] = _Policy(space)
    return space


def test_the_docs_hold_python_blocks():
    assert len(BLOCKS) >= 7, [(p, k) for p, k, _ in BLOCKS]


@pytest.mark.slow
@pytest.mark.net
@pytest.mark.parametrize("page, k, block", BLOCKS, ids=[f"{p}-{k}" for p, k, _ in BLOCKS])
def test_a_documented_python_block_runs(page, k, block, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    space = _namespace(tmp_path)
    if "connect(url)" not in block:
        exec(compile(block, f"{page} (Python block {k + 1})", "exec"), space)  # noqa: S102 - the docs own code
        return
    from helpers import websocket_server

    from hair.live.session import LiveSession

    with websocket_server(lambda: LiveSession(space["goals"], frame="openxr")) as port:  # a headset client's server
        space["url"] = f"ws://127.0.0.1:{port}"
        exec(compile(block, f"{page} (Python block {k + 1})", "exec"), space)  # noqa: S102
