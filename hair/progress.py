"""Progress of long work, one helper for every command: a bar on a terminal; elsewhere (a log, a CI job,
``nohup``) a line on stderr at every tenth of the work or every 30 s, whichever comes first; nothing when
it is off (``-q``)."""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["Progress"]

_EVERY_S = 30.0


class Progress:
    """``done`` of ``total`` units (``unit``), with the time so far and, part way, the time left.

    ``show``: False draws nothing; ``stream``: where (default stderr; a bar only where it is a terminal)."""

    def __init__(self, total: int, unit: str, label: str = "", show: bool = True, done: int = 0,
                 stream: TextIO | None = None) -> None:
        self.total, self.unit, self.label, self.show = max(int(total), 0), unit, label, show
        self.stream = stream or sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.done, self.extra = done, ""
        self._start = time.perf_counter()
        self._last_line, self._last_tenth = self._start, done * 10 // max(self.total, 1)

    def update(self, done: int | None = None, extra: str = "") -> None:
        """Move to ``done`` units (default one more); ``extra``: a short note after the count."""
        self.done = self.done + 1 if done is None else int(done)
        self.extra = extra
        if not self.show or not self.total:
            return
        now = time.perf_counter()
        tenth = self.done * 10 // self.total
        if self.tty:
            self._draw(now)
        elif tenth > self._last_tenth or now - self._last_line >= _EVERY_S or self.done >= self.total:
            self._last_tenth, self._last_line = tenth, now
            self.stream.write(self._text(now) + "\n")
            self.stream.flush()

    def _text(self, now: float) -> str:
        spent = now - self._start
        left = f", {spent * (self.total - self.done) / self.done:.0f} s left" if 0 < self.done < self.total else ""
        extra = f", {self.extra}" if self.extra else ""
        label = f"{self.label}: " if self.label else ""
        return f"  {label}{self.done}/{self.total} {self.unit}{extra}, {spent:.0f} s{left}"

    def _draw(self, now: float) -> None:
        width = 30
        filled = int(width * self.done / self.total)
        self.stream.write(f"\r  [{'#' * filled}{'.' * (width - filled)}]{self._text(now)}   ")
        if self.done >= self.total:
            self.stream.write("\n")
        self.stream.flush()
