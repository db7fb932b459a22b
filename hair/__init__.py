"""HAIR: head-mounted AR intention recognition for human-robot collaboration."""

import os as _os

# Headless by default: MuJoCo picks its GL backend when it is first imported.
_os.environ.setdefault("MUJOCO_GL", "egl")

from hair.errors import HairError, InvalidInputError, TraceFormatError, UnknownNameError
from hair.types import ACTIONS, IRRATIONAL, UNKNOWN, Action, Estimate, Goal, Observation

__all__ = [
    "ACTIONS",
    "IRRATIONAL",
    "UNKNOWN",
    "Action",
    "Estimate",
    "Goal",
    "HairError",
    "InvalidInputError",
    "Observation",
    "TraceFormatError",
    "UnknownNameError",
]
__version__ = "0.1.0"
