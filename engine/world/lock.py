"""An exclusive writer lock per world store: a `flock` on `<store>.lock` beside it.

The lock file is never deleted (deleting it would let two writers lock two
different files); the lock goes with the process, so a killed writer never
leaves a stale lock behind.
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path

from .block import StoreFormatError

__all__ = ["WriterLock", "StoreLockedError"]


class StoreLockedError(StoreFormatError):
    """Another process is writing this store."""


class WriterLock:
    """Holds the exclusive writer lock of the store at `path` until `release()`."""

    def __init__(self, path: str | Path, wait: bool = False) -> None:
        """Take the lock now; `StoreLockedError` if another writer holds it (unless `wait`)."""
        self.path = Path(str(path) + ".lock")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fd: int | None = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(self._fd, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
        except BlockingIOError:
            os.close(self._fd)
            self._fd = None
            raise StoreLockedError(f"{path}: another process is writing this store (lock "
                                   f"{self.path.name}); wait for it to finish") from None

    def release(self) -> None:
        """Let other writers in."""
        if self._fd is not None:
            os.close(self._fd)  # closing drops the flock
            self._fd = None

    def __enter__(self) -> WriterLock:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()
