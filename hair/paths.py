"""Where the project's data folders are: robots/, scenes/, scenarios/ at the checkout's top level.

``HAIR_HOME`` overrides the checkout (e.g. for an installed package pointed at a copy of the folders).
"""

from __future__ import annotations

import os
from pathlib import Path

from hair.errors import HairError

__all__ = ["data_dir", "project_root"]


def project_root() -> Path:
    """The folder holding robots/, scenes/ and scenarios/."""
    env = os.environ.get("HAIR_HOME")
    root = Path(env) if env else Path(__file__).resolve().parents[1]
    if not (root / "scenes").is_dir():
        where = f"HAIR_HOME={env}" if env else f"the checkout {root}"
        raise HairError(f"no scenes/ folder in {where}; set HAIR_HOME to the folder holding robots/ and scenes/")
    return root


def data_dir(name: str) -> Path:
    """``project_root() / name`` for one of robots, scenes, scenarios."""
    return project_root() / name
