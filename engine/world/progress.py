"""A one-line text progress bar for long jobs (world generation)."""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["ProgressBar"]


class ProgressBar:
    """Redraws `[#####.....] done/total unit  rate  ETA` on one line, at most 10 times a second."""

    def __init__(self, total: int, unit: str = "tiles", stream: TextIO | None = None,
                 enabled: bool = True, start: int = 0) -> None:
        """Count to `total`, starting at `start` (already done)."""
        self.total, self.done, self.unit = total, start, unit
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self._t0 = time.monotonic()
        self._start = start
        self._last = 0.0
        self._tty = self.stream.isatty() if hasattr(self.stream, "isatty") else False
        self._quarter = -1

    def advance(self, n: int = 1) -> None:
        """Count `n` more finished items."""
        self.done += n
        now = time.monotonic()
        if not self.enabled:
            return
        if not self._tty:  # a log file: one line per quarter, not a redraw per tile
            q = 4 * self.done // max(self.total, 1)
            if q > self._quarter:
                self._quarter = q
                self._draw(now, "\n")
        elif now - self._last > 0.1 or self.done >= self.total:
            self._last = now
            self._draw(now)

    def _draw(self, now: float, end: str = "") -> None:
        frac = self.done / self.total if self.total else 1.0
        bar = "#" * int(30 * frac)
        rate = (self.done - self._start) / max(now - self._t0, 1e-9)
        eta = (self.total - self.done) / rate if rate > 0 else float("inf")
        eta_s = f"{eta:5.0f}s" if eta != float("inf") else "    ?"
        self.stream.write(
            f"\r[{bar:<30}] {self.done}/{self.total} {self.unit} {rate:6.2f}/s ETA {eta_s}{end}"
        )
        self.stream.flush()

    def close(self) -> None:
        """End the line."""
        if self.enabled and self._tty:
            self._draw(time.monotonic())
            self.stream.write("\n")
            self.stream.flush()
