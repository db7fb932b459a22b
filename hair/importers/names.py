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

__all__ = ["match_name", "words"]

_SIDES = {"r": "right", "l": "left"}


def words(name: str) -> frozenset[str]:
    """The words of a joint name, lower case: ``mixamorig:RightHand`` -> {right, hand}."""
    bare = name.rsplit(":", 1)[-1]
    parts = re.findall(r"[A-Z]+(?![a-z])|[A-Z]?[a-z]+|\d+", bare)
    return frozenset(_SIDES.get(w.lower(), w.lower()) for w in parts)


def match_name(wanted: str, available: Iterable[str], what: str, source: str) -> str:
    """The name in ``available`` that is ``wanted``: itself if spelled so, else the one with the same words.

    Raises:
        TraceFormatError: None or several match (naming ``source``, the ``what`` and those there).
    """
    names = list(available)
    if wanted in names:
        return wanted
    same = [n for n in names if words(n) == words(wanted)]
    if len(same) == 1:
        return same[0]
    if same:
        raise TraceFormatError(f"{source}: {what} {wanted!r} is ambiguous: {same}; name one exactly")
    raise TraceFormatError(f"{source}: no {what} {wanted!r}; {what}s: {sorted(names)}")
