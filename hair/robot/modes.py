"""The arm's and the safety layer's modes, named once (string enums: they compare, print and serialise as
their names, so summaries and recordings read as before)."""

from __future__ import annotations

from enum import StrEnum

__all__ = ["EVENT_KINDS", "ArmMode", "SafetyMode"]


class ArmMode(StrEnum):
    """What the supervisor's arm is doing."""

    IDLE = "idle"
    MOVING = "moving"
    DWELLING = "dwelling"
    STOPPING = "stopping"
    HOLDING = "holding"
    RETREATING = "retreating"
    VELOCITY = "velocity"  # a policy drives the joint velocities (hair.env)


class SafetyMode(StrEnum):
    """What the safety layer does (:mod:`hair.robot.safety`)."""

    OFF = "off"
    STOP = "stop"
    SCALE = "scale"
    HYBRID = "hybrid"


EVENT_KINDS = ("chosen", "reached", "yielded", "cleared", "held", "stopped", "resumed")
"""The kinds of :class:`hair.robot.supervisor.RobotEvent` (what a scenario's ``Expect.events`` may name)."""
