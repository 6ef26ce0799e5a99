"""Progress and status lines on stderr that suit both a terminal and a log file.

On a terminal a line is rewritten in place (``\\r``). Anywhere else (CI logs, journald,
``2> file``) a carriage return does not rewind, so the same calls write whole lines, and
fewer of them: a percentage every ``log_step_pct``, a status line every ``log_every_s``.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["Percent", "StatusLine"]


def _is_tty(stream: TextIO) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False


class Percent:
    """``Percent("tracking")(fraction)`` shows ``tracking:  42%``; :meth:`done` ends the line."""

    def __init__(self, label: str, *, stream: TextIO | None = None, quiet: bool = False, log_step_pct: int = 10) -> None:
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.quiet = quiet
        self.tty = _is_tty(self.stream)
        self.step = 1 if self.tty else max(1, int(log_step_pct))
        self._last = -1
        self._open = False

    def __call__(self, fraction: float) -> None:
        if self.quiet:
            return
        pct = int(min(max(fraction, 0.0), 1.0) * 100)
        if pct // self.step == self._last // self.step and self._last >= 0:
            return
        self._last = pct
        if self.tty:
            print(f"\r{self.label}: {pct:3d}%", end="", file=self.stream, flush=True)
            self._open = True
        else:
            print(f"{self.label}: {pct:3d}%", file=self.stream, flush=True)

    def done(self) -> None:
        if self._open:
            print(file=self.stream, flush=True)
            self._open = False


class StatusLine:
    """``status(line, periodic=True)``: a live status line, rewritten in place on a terminal
    and written every ``log_every_s`` elsewhere; ``status(line)`` (a notice) always gets a
    line of its own."""

    def __init__(self, *, stream: TextIO | None = None, log_every_s: float = 10.0) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.tty = _is_tty(self.stream)
        self.every = log_every_s
        self._last = -float("inf")
        self._open = False

    def __call__(self, line: str, periodic: bool = False) -> None:
        if not periodic:
            self.done()
            print(line, file=self.stream, flush=True)
        elif self.tty:
            print(f"\r{line}", end="", file=self.stream, flush=True)
            self._open = True
        elif time.monotonic() - self._last >= self.every:
            self._last = time.monotonic()
            print(line, file=self.stream, flush=True)

    def done(self) -> None:
        if self._open:
            print(file=self.stream, flush=True)
            self._open = False
