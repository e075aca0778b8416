"""The progress bar of tile-by-tile world generation (a tqdm bar, see `engine.progress`)."""

from __future__ import annotations

from typing import TextIO

from engine.progress import progress_bar

__all__ = ["ProgressBar"]


class ProgressBar:
    """Counts finished items to `total` on stderr (a terminal only), starting at `start`."""

    def __init__(self, total: int, unit: str = "tiles", stream: TextIO | None = None,
                 enabled: bool = True, start: int = 0) -> None:
        """`stream` is accepted for compatibility; the bar always goes to stderr."""
        self.total, self.done, self.unit = total, start, unit
        self._bar = progress_bar(total, "worldgen", unit, enabled, initial=start)

    def advance(self, n: int = 1) -> None:
        """Count `n` more finished items."""
        self.done += n
        self._bar.update(n)

    def close(self) -> None:
        """Remove the bar."""
        self._bar.close()
