"""Seeking in a replay and dumping the states of a divergence, from its snapshots.

`seek(rec, make_app, tick, snapshots)` builds a fresh app for the recording, restores the
last snapshot before `tick` (engine.snapshot) and runs the recorded input on to the
state after `tick`, checking every state hash it passes. `dump_divergence` writes the
recorded and the replayed state of a diverging replay (npz each) and a JSON list of the
fields that differ, at the first snapshot tick at or after the divergence: the recording
knows its states only where it took a snapshot (record with `--snapshot-every 1` to have
one at every tick).
"""

from __future__ import annotations

import json
import os
import stat
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from engine.input import InputSource, RecordedInput
from engine.replay import Divergence, Recording, ReplayError, hash_mismatch, snapshot_digest
from engine.snapshot import SnapshotError, decode, differences, restore_snapshot, take_snapshot

if TYPE_CHECKING:
    from engine.app import App

__all__ = ["SnapshotFile", "SeekResult", "seek", "dump_divergence"]


class SnapshotFile:
    """The snapshots beside a replay file, read one at a time and checked by digest."""

    def __init__(self, rec: Recording, path: Path) -> None:
        self.rec, self.path = rec, Path(path)

    def load(self, tick: int) -> dict[str, np.ndarray]:
        """The state after `tick`; a ReplayError if the file is missing, short or changed."""
        ref = self.rec.snapshots[tick]
        what = f"{self.path}: snapshot of tick {tick}"
        try:
            fd = os.open(self.path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        except IsADirectoryError:
            raise ReplayError(f"{self.path}: is a directory; expected the snapshots file") \
                from None
        except OSError as exc:
            raise ReplayError(f"{self.path}: cannot read the snapshots file "
                              f"({exc.strerror})") from None
        try:
            st = os.fstat(fd)
            if stat.S_ISDIR(st.st_mode):
                raise ReplayError(f"{self.path}: is a directory; expected the snapshots file")
            if not stat.S_ISREG(st.st_mode):
                raise ReplayError(f"{self.path}: not a regular file; expected the snapshots "
                                  "file")
            if ref.offset + ref.length > st.st_size:
                raise ReplayError(f"{what}: truncated (the file has {st.st_size} bytes, the "
                                  f"snapshot ends at {ref.offset + ref.length})")
            blob = os.pread(fd, ref.length, ref.offset)
        finally:
            os.close(fd)
        if snapshot_digest(blob) != ref.digest:
            raise ReplayError(f"{what}: modified after recording (digest mismatch)")
        try:
            return decode(blob, what)
        except SnapshotError as exc:
            raise ReplayError(str(exc)) from None


@dataclass
class SeekResult:
    """An app at the state after `tick`, how it got there, and the first hash mismatch."""

    app: App
    tick: int
    start: int | None  # the snapshot tick restored; None: ran from the first tick
    ran: int  # ticks run
    checks: int  # recorded hashes compared on the way
    divergence: Divergence | None


def seek(rec: Recording, make_app: Callable[[Recording], App], tick: int,
         snapshots: SnapshotFile | None) -> SeekResult:
    """Build an app for `rec` at the state after `tick` (the caller closes `result.app`)."""
    if not 0 <= tick < rec.ticks:
        raise ReplayError(f"--to {tick}: the recording has ticks 0..{rec.ticks - 1}")
    # strictly before: at least one tick runs after the restore, so that what systems derive
    # in a tick from the restored state (vegetation batches, streamed blocks) exists again
    start = max((t for t in rec.snapshots if t < tick), default=None) \
        if snapshots is not None else None
    state = snapshots.load(start) if snapshots is not None and start is not None else None
    try:
        app = make_app(rec)
    except (TypeError, ValueError, KeyError) as exc:
        raise ReplayError(f"the recording's config cannot build the scene: {exc}") from None
    try:
        app.resources[InputSource] = RecordedInput(rec.events)
        app.run_ticks(0)
        first = 0
        if state is not None and start is not None:
            try:
                restore_snapshot(app, state, f"snapshot of tick {start}")
            except SnapshotError as exc:
                raise ReplayError(str(exc)) from None
            app.clock.tick = first = start + 1
        checks, divergence = 0, None
        for t in range(first, tick + 1):
            app.tick()
            if t in rec.hashes and divergence is None:
                checks += 1
                divergence = hash_mismatch(rec, t, app)
    except BaseException:
        app.close()
        raise
    return SeekResult(app, tick, start, tick + 1 - first, checks, divergence)


def dump_divergence(app: App, div: Divergence, rec: Recording, snapshots: SnapshotFile | None,
                    folder: Path) -> dict[str, Any]:
    """Write `recorded.npz`, `replayed.npz` and `diff.json` into `folder` for the replay
    `app` that diverged at `div.tick`; return the diff (also what diff.json holds).

    Both states are of the first snapshot tick at or after the divergence (`app` runs on
    to it); without one only the replayed state at the divergence is written.
    """
    from engine.atomic import atomic_path

    after = [t for t in rec.snapshots if t >= div.tick] if snapshots is not None else []
    out: dict[str, Any] = {"diverged_at": div.tick, "component": div.component,
                           "recorded_hash": div.expected, "replayed_hash": div.got}
    folder.mkdir(parents=True, exist_ok=True)
    if not after or snapshots is None:
        replayed = take_snapshot(app)
        out.update(tick=div.tick, recorded=None, differences=[],
                   note="the recording has no snapshot at or after this tick; record with "
                        "--snapshot-every to compare states")
    else:
        tick = min(after)
        app.run_ticks(tick - div.tick)
        replayed = take_snapshot(app)
        recorded = snapshots.load(tick)
        with atomic_path(folder / "recorded.npz") as tmp:
            np.savez_compressed(tmp, **recorded)  # type: ignore[arg-type]
        out.update(tick=tick, recorded="recorded.npz",
                   differences=differences(recorded, replayed))
    with atomic_path(folder / "replayed.npz") as tmp:
        np.savez_compressed(tmp, **replayed)  # type: ignore[arg-type]
    out["replayed"] = "replayed.npz"
    with atomic_path(folder / "diff.json") as tmp:
        tmp.write_text(json.dumps(out, indent=1, default=str) + "\n")
    return out
