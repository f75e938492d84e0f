"""The progress line of a sweep run."""

from __future__ import annotations

import math
import time
from typing import TextIO


def _clock(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "?"
    s = int(round(seconds))
    h, rem = divmod(s, 3600)
    m, s = divmod(rem, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class _Progress:
    """``sweep  120/1000 cases  12%  3.4 cases/s  0:42 elapsed  4:19 left`` on stderr.

    One line rewritten in place on a terminal; elsewhere (a log file) a line
    every ``every`` seconds.
    """

    def __init__(self, total: int, skipped: int, stream: TextIO | None, every: float = 10.0):
        self.total, self.skipped, self.stream = total, skipped, stream
        self.done = 0
        self.start = time.monotonic()
        self.last = -math.inf
        self.tty = bool(stream is not None and getattr(stream, "isatty", lambda: False)())
        self.every = 0.2 if self.tty else every
        self.width = 0

    def restart(self) -> None:
        self.start = time.monotonic()

    def line(self) -> str:
        now = time.monotonic() - self.start
        n = self.skipped + self.done
        rate = self.done / now if now > 0 else 0.0
        left = 0.0 if n >= self.total else (self.total - n) / rate if rate > 0 else math.inf
        pct = 100.0 * n / self.total if self.total else 100.0
        skipped = f" ({self.skipped} done before)" if self.skipped else ""
        speed = f"{rate:.1f} cases/s  " if self.done else ""
        return (
            f"sweep {n:>{len(str(self.total))}}/{self.total} cases{skipped}  {pct:3.0f}%  "
            f"{speed}{_clock(now)} elapsed  {_clock(left)} left"
        )

    def update(self, k: int = 1, force: bool = False) -> None:
        self.done += k
        if self.stream is None:
            return
        now = time.monotonic()
        if not force and now - self.last < self.every:
            return
        self.last = now
        text = self.line()
        if self.tty:
            self.stream.write("\r" + text.ljust(self.width))
            self.width = len(text)
        else:
            self.stream.write(text + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self.stream is None:
            return
        self.update(0, force=True)
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()

    def abort(self) -> None:
        """End a run that stopped on an error: on a terminal, end the line in
        place, so that the error starts a line of its own; elsewhere nothing (the
        error says how many cases are done)."""
        if self.stream is not None and self.tty and self.width:
            self.stream.write("\n")
            self.stream.flush()
            self.width = 0
