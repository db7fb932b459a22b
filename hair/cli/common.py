"""What several commands share: parameter overrides, printing timelines and actions, number lists, the display check."""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Sequence

from hair.errors import InvalidInputError


def plural(count: int, word: str, many: str | None = None) -> str:
    """``count`` and ``word``, in the plural unless one: "1 reach", "3 reaches", "2 session folders"."""
    return f"{count} {word if count == 1 else many or word + 's'}"


def parse_params(items: Sequence[str] | None) -> dict[str, str]:
    """``["alpha=0.2", "m=5"]`` -> ``{"alpha": "0.2", "m": "5"}``; values are typed by the preset."""
    out: dict[str, str] = {}
    for item in items or ():
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise InvalidInputError(f"--param must look like key=value, got {item!r}")
        out[key.strip()] = value.strip()
    return out


def print_segments(estimates, file=None) -> None:
    """The estimate timeline as segments, with each segment's peak probability (and, for two-hand
    estimates, the hands it came from)."""
    from hair.estimation.metrics import estimate_segments

    k = 0
    for seg in estimate_segments(estimates):
        peak = 0.0
        hands: list[str] = []
        while k < len(estimates) and estimates[k].t <= seg.t_end and (estimates[k].state == seg.state or peak == 0.0):
            peak = max(peak, estimates[k].prob(seg.state))
            if estimates[k].hand is not None and (not hands or hands[-1] != estimates[k].hand):
                hands.append(estimates[k].hand)
            k += 1
        by = f", {' then '.join(hands)} hand" if hands else ""
        print(f"  {seg.t_start:7.3f} - {seg.t_end:7.3f} s  {seg.state:<12} (peak p {peak:.2f}{by})", file=file)


def print_actions(actions: dict, file=None) -> None:
    """Each hand's action timeline, ``actions`` by hand (``hand actions`` when there is one hand, else
    ``right hand actions`` and ``left hand actions``); hands without actions are left out."""
    from hair.estimation.metrics import state_segments

    actions = {side: acts for side, acts in actions.items() if acts}
    for side, acts in actions.items():
        segments = state_segments([a.t for a in acts], [a.label for a in acts])
        print(f"{'hand' if len(actions) == 1 else side + ' hand'} actions:", file=file)
        for seg in segments:
            print(f"  {seg.t_start:7.3f} - {seg.t_end:7.3f} s  {seg.state}", file=file)


def bad_rows(args: argparse.Namespace):
    """With ``--skip-bad-rows``: a callback that reports a malformed trace row on stderr (the estimate
    goes on without it); otherwise None, and the first malformed row stops the run."""
    if not args.skip_bad_rows:
        return None

    def report(exc: Exception) -> None:
        print(f"hair: skipped {exc}", file=sys.stderr)

    return report


def numbers(count: int, flag: str, form: str, non_negative: bool = False):
    """An argparse type: ``count`` comma-separated finite numbers (>= 0 with ``non_negative``)."""
    def parse(text: str) -> tuple[float, ...]:
        try:
            values = tuple(float(p) for p in text.split(","))
        except ValueError:
            values = ()
        if len(values) != count or not all(math.isfinite(v) and (v >= 0 or not non_negative) for v in values):
            kind = "numbers >= 0" if non_negative else "finite numbers"
            raise argparse.ArgumentTypeError(f"{flag} takes {form} ({count} {kind}), got {text!r}")
        return values
    return parse


NO_DISPLAY = "no display here (DISPLAY and WAYLAND_DISPLAY are unset)"


def no_display() -> bool:
    """Whether a native viewer window cannot open here (Linux without X11 or Wayland)."""
    return sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def long_segments(states: list, min_segment: float) -> list:
    """The ``[t_start, t_end, state]`` rows lasting at least ``min_segment`` seconds. The summary's times
    are rounded to the millisecond, so 4.717 - 4.617 is a hair under 0.1: compare at that precision."""
    return [row for row in states if round(row[1] - row[0], 6) >= min_segment]
