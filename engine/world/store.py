"""World store: one SQLite file per world, blocks as compressed, checksummed blobs.

Layout (SQLite, WAL journal):

* ``meta(key TEXT PRIMARY KEY, value TEXT)`` -- the header: ``format_version``, ``size``
  (vertices per side), ``block_size``, ``seed``, ``codec``, ``base_height``, ``recipe`` (JSON),
  and free keys (``worldgen_complete``, ...).
* ``blocks(id INTEGER PRIMARY KEY, bx, bz, crc, data BLOB)`` with ``id = bz * nb + bx``.

Every write is one SQLite transaction (a batch of blocks commits together or not at all), so
after any crash a block holds its old or its new blob. Every read checks the crc32 and the id
inside the blob; a failing block raises `CorruptBlockError` naming the block and is never
returned as data. A block that was never written reads as `None` (the `Terrain` API fills it
with the flat base height) -- unless the store is marked complete (``worldgen_complete``):
then a missing block is damage and raises `CorruptBlockError` too. SQLite errors while
reading a block (a truncated or overwritten file) are reported the same way. Connections are
per thread: readers in other threads (the `TerrainView` loader) read while one writer writes.
"""

from __future__ import annotations

import json
import math
import sqlite3
import threading
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .block import BlockData, CorruptBlockError, StoreFormatError, StoreWriteError
from .codec import CODECS, DEFAULT_CODEC, BlobError, checksum, decode_block, encode_block

__all__ = ["FORMAT_VERSION", "StoreHeader", "WorldStore"]

FORMAT_VERSION = 1
_PAGE_SIZE = 32768
MAX_WORLD_SIZE = (1 << 24) + 1  # vertices per side
MAX_REPORTED_MISSING = 1000  # `verify` names this many missing blocks, then counts the rest


@dataclass(slots=True, frozen=True)
class StoreHeader:
    """What a store file records about its world (see the module docstring)."""

    size: int
    block_size: int = 256
    seed: int = 0
    codec: str = DEFAULT_CODEC
    base_height: float = 0.0
    recipe: dict[str, Any] = field(default_factory=dict)
    format_version: int = FORMAT_VERSION

    @property
    def blocks_per_side(self) -> int:
        """Blocks along x (and z): ceil(size / block_size)."""
        return -(-self.size // self.block_size)

    def validate(self) -> None:
        """Raise `StoreFormatError` for a size, block size or codec that cannot work."""
        bs = self.block_size
        if bs < 8 or bs > 8192 or bs & (bs - 1):
            raise StoreFormatError(f"block size {bs} is not a power of two in [8, 8192]")
        if not 1 <= self.size <= MAX_WORLD_SIZE:
            raise StoreFormatError(f"world size {self.size} must be 1..{MAX_WORLD_SIZE}")
        if self.codec not in CODECS:
            raise StoreFormatError(f"unknown codec {self.codec!r}; known: {sorted(CODECS)}")


class WorldStore:
    """One world's block store on disk (thread-safe: one SQLite connection per thread)."""

    def __init__(self, path: str | Path, header: StoreHeader, readonly: bool = False) -> None:
        """Use `WorldStore.create` or `WorldStore.open` instead."""
        self.path = Path(path)
        self.header = header
        self.readonly = readonly
        self.reads = 0
        self.writes = 0
        self._local = threading.local()
        self._lock = threading.Lock()
        self._conns: list[sqlite3.Connection] = []
        self._closed = False
        self._complete: bool | None = None

    # -- opening -------------------------------------------------------------------------
    @classmethod
    def create(
        cls,
        path: str | Path,
        size: int,
        block_size: int = 256,
        seed: int = 0,
        recipe: dict[str, Any] | None = None,
        codec: str = DEFAULT_CODEC,
        base_height: float = 0.0,
        overwrite: bool = False,
    ) -> WorldStore:
        """Create a new empty store file with this header (error if it exists, unless overwrite)."""
        header = StoreHeader(size, block_size, seed, codec, float(base_height), dict(recipe or {}))
        header.validate()
        path = Path(path)
        if path.exists():
            if not overwrite:
                raise StoreFormatError(f"{path}: already exists (pass overwrite to replace it)")
            for suffix in ("", "-wal", "-shm"):
                Path(str(path) + suffix).unlink(missing_ok=True)
        store = cls(path, header)
        con = store._conn()
        with con:
            con.execute("CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT NOT NULL)")
            con.execute(
                "CREATE TABLE blocks(id INTEGER PRIMARY KEY, bx INTEGER NOT NULL,"
                " bz INTEGER NOT NULL, crc INTEGER NOT NULL, data BLOB NOT NULL)"
            )
            rows = {
                "format_version": str(FORMAT_VERSION),
                "size": str(size),
                "block_size": str(block_size),
                "seed": str(seed),
                "codec": codec,
                "base_height": repr(float(base_height)),
                "recipe": json.dumps(header.recipe, sort_keys=True),
            }
            con.executemany("INSERT INTO meta VALUES (?, ?)", rows.items())
        return store

    @classmethod
    def open(cls, path: str | Path, readonly: bool = False) -> WorldStore:
        """Open an existing store; `StoreFormatError` if it is missing or not a world store."""
        path = Path(path)
        if not path.is_file():
            raise StoreFormatError(f"{path}: no such world store")
        store = cls(path, StoreHeader(size=1), readonly)
        try:
            meta = dict(store._conn().execute("SELECT key, value FROM meta"))
            header = StoreHeader(
                size=int(meta["size"]),
                block_size=int(meta["block_size"]),
                seed=int(meta["seed"]),
                codec=meta["codec"],
                base_height=float(meta["base_height"]),
                recipe=json.loads(meta["recipe"]),
                format_version=int(meta["format_version"]),
            )
        except (sqlite3.DatabaseError, KeyError, ValueError, TypeError, RecursionError) as exc:
            store.close()
            raise StoreFormatError(f"{path}: not a terra world store ({exc})") from exc
        if not isinstance(header.recipe, dict) or not math.isfinite(header.base_height):
            store.close()
            raise StoreFormatError(f"{path}: not a terra world store (bad recipe or base height)")
        if header.format_version > FORMAT_VERSION:
            store.close()
            raise StoreFormatError(
                f"{path}: format version {header.format_version} is newer than this"
                f" program's {FORMAT_VERSION}"
            )
        header.validate()
        store.header = header
        return store

    def _conn(self) -> sqlite3.Connection:
        """This thread's connection (made on first use)."""
        con = getattr(self._local, "con", None)
        if con is not None:
            return con
        if self._closed:
            raise StoreFormatError(f"{self.path}: store is closed")
        if self.readonly:
            con = sqlite3.connect(
                f"file:{self.path}?mode=ro", uri=True, timeout=30, check_same_thread=False
            )
        else:
            con = sqlite3.connect(self.path, timeout=30, check_same_thread=False)
            con.execute(f"PRAGMA page_size={_PAGE_SIZE}")
            con.execute("PRAGMA journal_mode=WAL")
            con.execute("PRAGMA synchronous=NORMAL")
        con.isolation_level = None  # explicit BEGIN/COMMIT below
        self._local.con = con
        with self._lock:
            self._conns.append(con)
        return con

    # -- blocks --------------------------------------------------------------------------
    def _bid(self, bx: int, bz: int) -> int:
        nb = self.header.blocks_per_side
        if not (0 <= bx < nb and 0 <= bz < nb):
            raise IndexError(f"block {(bx, bz)} is outside the {nb}x{nb} blocks of {self.path}")
        return bz * nb + bx

    @property
    def complete(self) -> bool:
        """Whether a generator marked this store as completely written."""
        if self._complete is None:
            try:
                self._complete = self.get_meta("worldgen_complete") == "1"
            except sqlite3.DatabaseError:
                self._complete = False
        return self._complete

    def completeness(self) -> tuple[int, int]:
        """(blocks stored, blocks the world has)."""
        nb = self.header.blocks_per_side
        try:
            have = self._conn().execute("SELECT COUNT(*) FROM blocks").fetchone()[0]
        except sqlite3.DatabaseError as exc:
            raise StoreFormatError(f"{self.path}: cannot count blocks ({exc})") from exc
        return int(have), nb * nb

    def read_blob(self, bx: int, bz: int) -> bytes | None:
        """The checked blob of block (bx, bz), or None if never written."""
        try:
            row = (
                self._conn()
                .execute("SELECT crc, data FROM blocks WHERE id = ?", (self._bid(bx, bz),))
                .fetchone()
            )
        except sqlite3.DatabaseError as exc:
            raise CorruptBlockError(str(self.path), (bx, bz), f"unreadable ({exc})") from exc
        self.reads += 1
        if row is None:
            if self.complete:
                raise CorruptBlockError(str(self.path), (bx, bz),
                                        "missing from a store marked complete")
            return None
        crc, blob = row
        if not isinstance(blob, bytes) or not isinstance(crc, int):
            raise CorruptBlockError(str(self.path), (bx, bz), "row holds no blob")
        if checksum(blob) != crc:
            raise CorruptBlockError(
                str(self.path), (bx, bz), f"checksum mismatch (stored {crc:#010x},"
                f" data {checksum(blob):#010x})"
            )
        return bytes(blob)

    def read_block(self, bx: int, bz: int) -> BlockData | None:
        """Decode block (bx, bz); None if never written; `CorruptBlockError` if damaged."""
        blob = self.read_blob(bx, bz)
        if blob is None:
            return None
        try:
            return decode_block(blob, expect=(bx, bz), expect_size=self.header.block_size)
        except BlobError as exc:
            raise CorruptBlockError(str(self.path), (bx, bz), str(exc)) from exc

    def encode(self, block: BlockData) -> bytes:
        """Encode a block with this store's codec (usable from worker processes too)."""
        return encode_block(block, self.header.codec)

    def write_blocks(self, blocks: Iterable[BlockData]) -> int:
        """Write blocks in one transaction (all or none); return how many."""
        return self.write_blobs((b.bx, b.bz, self.encode(b)) for b in blocks)

    def write_block(self, block: BlockData) -> None:
        """Write one block atomically."""
        self.write_blocks([block])

    def write_blobs(self, blobs: Iterable[tuple[int, int, bytes]], meta: dict | None = None) -> int:
        """Write encoded blobs (and optional meta keys) in one transaction; return how many."""
        if self.readonly:
            raise StoreFormatError(f"{self.path}: opened read-only")
        rows = [(self._bid(bx, bz), bx, bz, checksum(b), b) for bx, bz, b in blobs]
        con = self._conn()
        try:
            con.execute("BEGIN IMMEDIATE")
            try:
                con.executemany("INSERT OR REPLACE INTO blocks VALUES (?, ?, ?, ?, ?)", rows)
                if meta:
                    con.executemany(
                        "INSERT OR REPLACE INTO meta VALUES (?, ?)",
                        [(k, str(v)) for k, v in meta.items()],
                    )
                con.execute("COMMIT")
            except BaseException:
                # SQLite may already have rolled back (a full disk does that); the real
                # cause is the exception in flight, never the failed ROLLBACK
                if con.in_transaction:
                    try:
                        con.execute("ROLLBACK")
                    except sqlite3.Error:
                        pass
                raise
        except sqlite3.Error as exc:
            raise StoreWriteError(
                f"{self.path}: cannot write {len(rows)} block(s): {exc}; what was committed "
                "before is kept (run the same command again to resume)") from exc
        self.writes += len(rows)
        if meta and "worldgen_complete" in meta:
            self._complete = None
        return len(rows)

    def has_block(self, bx: int, bz: int) -> bool:
        """Whether block (bx, bz) has been written."""
        q = "SELECT 1 FROM blocks WHERE id = ?"
        return self._conn().execute(q, (self._bid(bx, bz),)).fetchone() is not None

    def block_ids(self) -> set[tuple[int, int]]:
        """Ids of every written block."""
        return {(bx, bz) for bx, bz in self._conn().execute("SELECT bx, bz FROM blocks")}

    def verify(self) -> list[tuple[tuple[int, int], str]]:
        """Check every block; return `[(block id, why)]` for the damaged ones.

        Every stored block is read and decoded. In a store marked complete, missing blocks
        are damage too: the first `MAX_REPORTED_MISSING` are named, one more entry counts
        the rest (so a header claiming a huge world cannot make a huge list).
        """
        try:
            rows = self.block_ids()
        except sqlite3.DatabaseError as exc:
            raise StoreFormatError(f"{self.path}: cannot list blocks ({exc})") from exc
        ids = sorted(b for b in rows if all(isinstance(c, int) for c in b))
        bad = [((-1, -1), f"{self.path}: a row with the damaged block id {b!r}")
               for b in rows if not all(isinstance(c, int) for c in b)]
        for bx, bz in ids:
            try:
                self.read_block(bx, bz)
            except (CorruptBlockError, IndexError) as exc:
                bad.append(((bx, bz), str(exc)))
        if self.complete:
            bad += self._missing(set(ids))
        return sorted(bad, key=lambda b: (b[0][1], b[0][0]))

    def _missing(self, have: set[tuple[int, int]]) -> list[tuple[tuple[int, int], str]]:
        nb = self.header.blocks_per_side
        n_missing = nb * nb - sum(1 for bx, bz in have if 0 <= bx < nb and 0 <= bz < nb)
        out: list[tuple[tuple[int, int], str]] = []
        for i in range(nb * nb):
            if len(out) >= min(n_missing, MAX_REPORTED_MISSING):
                break
            bid = (i % nb, i // nb)
            if bid not in have:
                out.append((bid, f"{self.path}: block {bid}: missing from a store marked "
                                 "complete"))
        if n_missing > len(out):
            last = out[-1][0] if out else (0, 0)
            out.append((last, f"{self.path}: {n_missing - len(out)} more blocks missing"))
        return out

    # -- meta ----------------------------------------------------------------------------
    def get_meta(self, key: str, default: str | None = None) -> str | None:
        """One header value as text (or default)."""
        row = self._conn().execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        return default if row is None else row[0]

    def set_meta(self, key: str, value: object) -> None:
        """Set one header value (its own transaction)."""
        self.write_blobs([], meta={key: value})

    def file_bytes(self) -> int:
        """Bytes on disk: the store file plus its WAL."""
        total = 0
        for suffix in ("", "-wal"):
            p = Path(str(self.path) + suffix)
            total += p.stat().st_size if p.exists() else 0
        return total

    def checkpoint(self) -> None:
        """Fold the WAL back into the main file (so `file_bytes` is the store's size)."""
        self._conn().execute("PRAGMA wal_checkpoint(TRUNCATE)")

    def close(self) -> None:
        """Close every connection this store opened (in any thread)."""
        with self._lock:
            conns, self._conns = self._conns, []
            self._closed = True
        for con in conns:
            try:
                con.close()
            except sqlite3.ProgrammingError:
                pass
        self._local = threading.local()

    def __enter__(self) -> WorldStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def block_range(self, lo: int, hi: int) -> range:
        """Block indices covering vertex range [lo, hi) along one axis."""
        bs = self.header.block_size
        return range(lo // bs, math.ceil(hi / bs))
