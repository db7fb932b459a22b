"""Segment and joint names as skeletons spell them: ``right_hand``, ``RightHand``, ``mixamorig:RightHand``,
``R_Hand`` and ``HandRight`` are one joint.

Mocap tools name the same body part differently (CMU's and LAFAN1's BVH files ``RightHand``, Mixamo's
``mixamorig:RightHand``, Kinect's ``HandRight``, human-robot-animations' ``right_hand``), so a name the user
gives (or the default) that the file does not spell exactly is matched by its words: split at separators
and case changes, a namespace before ``:`` dropped, ``r``/``l`` read as right/left, word order ignored.
Only an unambiguous match is taken; otherwise the error lists the names the file has.
"""

from __future__ import annotations

import re
from collections.abc import Iterable

from hair.errors import TraceFormatError

__all__ = ["DEFAULT_HANDS", "hand_names", "match_name", "words"]

_SIDES = {"r": "right", "l": "left"}
DEFAULT_HANDS = {"right": "right_hand", "left": "left_hand"}
"""The hand segments looked for when none is named (by their words: ``RightHand`` too)."""


def words(name: str) -> frozenset[str]:
    """The words of a joint name, lower case: ``mixamorig:RightHand`` -> {right, hand}."""
    bare = name.rsplit(":", 1)[-1]
    parts = re.findall(r"[A-Z]+(?![a-z])|[A-Z]?[a-z]+|\d+", bare)
    return frozenset(_SIDES.get(w.lower(), w.lower()) for w in parts)


def _same(wanted: str, names: list[str]) -> list[str]:
    return [wanted] if wanted in names else [n for n in names if words(n) == words(wanted)]


def match_name(wanted: str, available: Iterable[str], what: str, source: str) -> str:
    """The name in ``available`` that is ``wanted``: itself if spelled so, else the one with the same words.

    Raises:
        TraceFormatError: None or several match (naming ``source``, the ``what`` and those there).
    """
    names = list(available)
    same = _same(wanted, names)
    if len(same) == 1:
        return same[0]
    if same:
        raise TraceFormatError(f"{source}: {what} {wanted!r} is ambiguous: {same}; name one exactly")
    raise TraceFormatError(f"{source}: no {what} {wanted!r}; {what}s: {sorted(names)}")


def hand_names(hands: dict[str, str] | None, available: Iterable[str], what: str, source: str) -> dict[str, str]:
    """Each hand's name in the file. Hands named must be there; with none named, those of
    :data:`DEFAULT_HANDS` the file has (a recording of one hand needs no flag), at least one."""
    names = list(available)
    if hands:
        return {h: match_name(name, names, what, source) for h, name in hands.items()}
    found = {h: match_name(name, names, what, source) for h, name in DEFAULT_HANDS.items() if _same(name, names)}
    if not found:
        raise TraceFormatError(f"{source}: no hand {what} (looked for {' and '.join(DEFAULT_HANDS.values())}, "
                               f"also spelled otherwise); {what}s: {sorted(names)}; name one with --right or --left")
    return found
