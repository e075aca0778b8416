"""What tells a file's versions apart without reading it: its modification time and size.

Kept apart from engine.hot_reload so that the mod loader, which notes the files it reads,
does not import the watcher that reloads mods.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["Signature", "signature"]

Signature = tuple[int, int] | None


def signature(path: Path) -> Signature:
    """A file's modification time (ns) and size; None when it is missing."""
    try:
        st = os.stat(path)
    except OSError:  # deleted or renamed away mid-save: a change too
        return None
    return st.st_mtime_ns, st.st_size
