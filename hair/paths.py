"""Where the project's data folders are: robots/, scenes/, scenarios/ at the checkout's top level.

``HAIR_HOME`` overrides the checkout (e.g. for an installed package pointed at a copy of the folders);
``HAIR_RECORDINGS`` names the real recordings (:func:`recordings_dir`).
"""

from __future__ import annotations

import os
from pathlib import Path

from hair.errors import HairError

__all__ = ["RECORDINGS_SOURCE", "data_dir", "project_root", "recordings_dir"]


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


RECORDINGS_SOURCE = ("https://github.com/JakobThumm/human-robot-animations", "4a177d1703f6c09160e0e2ca4b937c4d7f5fbbec",
                     "MIT")
"""Where the real recordings come from: the repository, the commit the project measured on, the licence."""


def recordings_dir() -> Path:
    """The real Vicon recordings (the task folders of human-robot-animations): ``HAIR_RECORDINGS``, else
    ``../shared/data/human-robot-animations`` beside the checkout (docs/real_motion.md says how to get
    them). The folder may not exist: callers say so."""
    env = os.environ.get("HAIR_RECORDINGS")
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[2] / "shared" / "data" / "human-robot-animations"
