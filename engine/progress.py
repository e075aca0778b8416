"""Progress bars for long commands: tqdm on stderr, only on a terminal, only after 2 s.

Output piped to a file or another program gets no bar at all, and a command that
finishes within two seconds never draws one.
"""

from __future__ import annotations

import sys
from typing import Any

from tqdm import tqdm

__all__ = ["progress_bar", "DELAY_S"]

DELAY_S = 2.0


def progress_bar(total: int | None, desc: str, unit: str = "it", enabled: bool = True,
                 initial: int = 0) -> Any:
    """A tqdm bar counting to `total` (disabled unless `enabled` and stderr is a terminal)."""
    show = enabled and hasattr(sys.stderr, "isatty") and sys.stderr.isatty()
    return tqdm(total=total, desc=desc, unit=unit, initial=initial, file=sys.stderr,
                disable=not show, delay=DELAY_S, leave=False, dynamic_ncols=True)
