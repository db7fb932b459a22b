"""HAIR: head-mounted AR intention recognition for human-robot collaboration."""

from hair.errors import HairError, InvalidInputError, TraceFormatError, UnknownNameError
from hair.types import IRRATIONAL, UNKNOWN, Estimate, Goal, Observation

__all__ = [
    "Goal",
    "Observation",
    "Estimate",
    "UNKNOWN",
    "IRRATIONAL",
    "HairError",
    "InvalidInputError",
    "TraceFormatError",
    "UnknownNameError",
]
__version__ = "0.1.0"
