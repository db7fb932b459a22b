"""The project's exceptions: one root, one subclass per domain.

Every message names the field, the value that was given and what is allowed, so a caller can fix the
input without reading the source.
"""

from __future__ import annotations

__all__ = ["HairError", "InvalidInputError", "TraceFormatError", "UnknownNameError"]


class HairError(Exception):
    """Root of every error HAIR raises on purpose."""


class InvalidInputError(HairError, ValueError):
    """A caller passed a bad value: non-finite, wrongly shaped, out of range, inconsistent."""


class UnknownNameError(InvalidInputError, KeyError):
    """A name (goal id, scenario, preset, parameter) that does not exist; the message lists those that do."""

    def __str__(self) -> str:  # KeyError would quote the message; show it as written.
        return str(self.args[0]) if self.args else ""


class TraceFormatError(InvalidInputError):
    """A trace or goals file that cannot be read; the message names the file and the line."""
