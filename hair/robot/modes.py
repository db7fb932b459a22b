"""The arm's and the safety layer's modes, named once (string enums: they compare, print and serialise as
their names, so summaries and recordings read as before)."""

from __future__ import annotations

from enum import StrEnum

__all__ = ["ArmMode", "SafetyMode"]


class ArmMode(StrEnum):
    """What the supervisor's arm is doing."""

    IDLE = "idle"
    MOVING = "moving"
    DWELLING = "dwelling"
    STOPPING = "stopping"
    HOLDING = "holding"
    RETREATING = "retreating"


class SafetyMode(StrEnum):
    """What the safety layer does (:mod:`hair.robot.safety`)."""

    OFF = "off"
    STOP = "stop"
    SCALE = "scale"
    HYBRID = "hybrid"
