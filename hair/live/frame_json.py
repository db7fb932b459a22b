"""The live frames' JSON, parsed and written by orjson (a seventh of the standard library's time per
frame: 7 against 56 us for a two-hand frame, and more after the idle gap between a headset's frames,
when every step runs from a cold cache), with the standard library's reading where orjson refuses.

orjson reads strict JSON; the standard library also reads ``NaN`` and ``Infinity``, which some senders
write. Such a frame is parsed by the standard library, so the schema and the checks after it name the
field that is not finite, as before; a frame neither reads raises :class:`json.JSONDecodeError` with the
standard library's message (line, column).
"""

from __future__ import annotations

import json
from typing import Any

import orjson

__all__ = ["dumps", "loads"]


def loads(text: str | bytes) -> Any:
    """A frame's JSON text (or UTF-8 bytes) as Python values."""
    try:
        return orjson.loads(text)
    except orjson.JSONDecodeError:
        return json.loads(text)  # NaN, Infinity, or the standard library's error naming where


def dumps(value: Any) -> str:
    """An answer as JSON text; numpy arrays and scalars as lists and numbers, a non-finite float as
    ``null`` (strict JSON, which every client reads)."""
    return orjson.dumps(value, option=orjson.OPT_SERIALIZE_NUMPY).decode()
