"""World store: one SQLite file per world, blocks as compressed, checksummed blobs.

Layout (SQLite, WAL journal):

* ``meta(key TEXT PRIMARY KEY, value TEXT)`` -- the header: ``format_version``, ``size``
  (vertices per side), ``block_size``, ``seed``, ``codec``, ``base_height``, ``recipe`` (JSON),
  ``header_crc`` (crc32 of those seven values, see `header_checksum`), and free keys
  (``worldgen_complete``, ...). A store written before ``header_crc`` existed opens with
  `WorldStore.header_state` "unchecked"; one whose header no longer matches its checksum is
  refused (`verify` opens it anyway, to report it).
* ``blocks(id INTEGER PRIMARY KEY, bx, bz, crc, data BLOB)`` with ``id = bz * nb + bx``.

Every write is one SQLite transaction (a batch of blocks commits together or not at all), so
after any crash a block holds its old or its new blob. Every read checks the crc32 and the id
inside the blob; a failing block raises `CorruptBlockError` naming the block and is never
returned as data. A block that was never written reads as `None` (the `Terrain` API fills it
with the flat base height) -- unless the store is marked complete (``worldgen_complete``):
then a missing block is damage and raises `CorruptBlockError` too. SQLite errors while
reading a block (a truncated or overwritten file) are reported the same way, and so is a
block whose values are absurd (`block.value_problem`: heights beyond 100 km, material ids
outside the material table, normals not unit length).

Opening never trusts the header: a file is identified through a read-only connection (a
foreign SQLite file is refused before anything is written to it), and the header is checked
against what the file holds (block ids inside the world, the block size inside the blobs, the
recipe's size). Read-only connections use ``immutable=1`` where the folder is not writable
(WAL needs a ``-shm`` file beside the store otherwise). Connections are per thread: readers in
other threads (the `TerrainView` loader) read while one writer writes.
"""

from __future__ import annotations

import json
import math
import os
import sqlite3
import threading
import zlib
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .block import BlockData, CorruptBlockError, StoreFormatError, StoreWriteError, value_problem
from .codec import (
    _HEAD,
    _MAGIC,
    CODECS,
    DEFAULT_CODEC,
    BlobError,
    checksum,
    decode_block,
    encode_block,
)

__all__ = ["FORMAT_VERSION", "StoreHeader", "WorldStore", "header_checksum", "identify_problem",
           "readonly_uri"]

FORMAT_VERSION = 1
_PAGE_SIZE = 32768
MAX_WORLD_SIZE = (1 << 24) + 1  # vertices per side
MAX_REPORTED_MISSING = 1000  # `verify` names this many missing blocks, then counts the rest
HEADER_KEYS = ("format_version", "size", "block_size", "seed", "codec", "base_height", "recipe")
_HEADER_PARSERS: dict[str, Any] = {
    "size": int, "block_size": int, "seed": int, "codec": str, "base_height": float,
    "recipe": json.loads, "format_version": int,
}


def header_checksum(meta: dict[str, str]) -> int:
    """crc32 of the header values as stored (text), in `HEADER_KEYS` order."""
    text = "\n".join(f"{k}={meta.get(k, '')}" for k in HEADER_KEYS)
    return zlib.crc32(text.encode("utf-8", "surrogatepass"))


def readonly_uri(path: Path) -> str:
    """A SQLite URI opening `path` read-only; ``immutable=1`` where its folder is not writable.

    A WAL store needs its ``-shm`` file, which a reader cannot create in a read-only folder;
    immutable skips it, and ignores a ``-wal`` there (which only a writer that crashed leaves
    with content; the block checksums still hold). The path is percent-encoded, so names with
    ``?`` or ``#`` open the right file.
    """
    uri = path.absolute().as_uri() + "?mode=ro"
    if not os.access(path.absolute().parent, os.W_OK):
        uri += "&immutable=1"
    return uri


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
            raise StoreFormatError(f"header field 'block_size': block size {bs} is not a power "
                                   "of two in [8, 8192]")
        if not 1 <= self.size <= MAX_WORLD_SIZE:
            raise StoreFormatError(f"header field 'size': world size {self.size} must be "
                                   f"1..{MAX_WORLD_SIZE}")
        if self.codec not in CODECS:
            raise StoreFormatError(f"header field 'codec': unknown codec {self.codec!r}; "
                                   f"known: {sorted(CODECS)}")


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
        self.header_state = "ok"  # "unchecked": no header checksum; "mismatch": see `open`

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
        try:
            store._create_tables(header)
        except sqlite3.Error as exc:
            store.close()
            for suffix in ("", "-wal", "-shm"):
                Path(str(path) + suffix).unlink(missing_ok=True)
            raise StoreWriteError(f"{path}: cannot create the store: {exc}") from exc
        return store

    def _create_tables(self, header: StoreHeader) -> None:
        con = self._conn()
        with con:
            con.execute("CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT NOT NULL)")
            con.execute(
                "CREATE TABLE blocks(id INTEGER PRIMARY KEY, bx INTEGER NOT NULL,"
                " bz INTEGER NOT NULL, crc INTEGER NOT NULL, data BLOB NOT NULL)"
            )
            rows = {
                "format_version": str(FORMAT_VERSION),
                "size": str(header.size),
                "block_size": str(header.block_size),
                "seed": str(header.seed),
                "codec": header.codec,
                "base_height": repr(float(header.base_height)),
                "recipe": json.dumps(header.recipe, sort_keys=True),
            }
            rows["header_crc"] = str(header_checksum(rows))
            con.executemany("INSERT INTO meta VALUES (?, ?)", rows.items())

    @classmethod
    def open(cls, path: str | Path, readonly: bool = False,
             check_header: bool = True) -> WorldStore:
        """Open an existing store; `StoreFormatError` if it is missing or not a world store.

        The header is checked against the file before anything is trusted (see the module
        docstring); a header that fails its checksum is refused unless `check_header` is False
        (then `header_state` says "mismatch", for `verify` to report).
        """
        path = Path(path)
        if not path.is_file():
            raise StoreFormatError(f"{path}: no such world store")
        meta, facts = _identify(path)
        missing = [k for k in HEADER_KEYS if k not in meta]
        if missing:
            raise StoreFormatError(f"{path}: not a terra world store (its header lacks "
                                   f"{', '.join(missing)})")
        values: dict[str, Any] = {}
        for key, parse in _HEADER_PARSERS.items():
            try:
                values[key] = parse(meta[key])
            except (ValueError, TypeError, RecursionError):
                raise StoreFormatError(f"{path}: header field {key!r} ({meta[key][:40]!r}) is "
                                       "not readable") from None
        if not isinstance(values["recipe"], dict):
            raise StoreFormatError(f"{path}: header field 'recipe' is not a JSON object")
        if not math.isfinite(values["base_height"]):
            raise StoreFormatError(f"{path}: header field 'base_height' is not finite")
        header = StoreHeader(**values)
        if header.format_version > FORMAT_VERSION:
            raise StoreFormatError(
                f"{path}: format version {header.format_version} is newer than this"
                f" program's {FORMAT_VERSION}"
            )
        try:
            header.validate()
        except StoreFormatError as exc:
            raise StoreFormatError(f"{path}: {exc}") from None
        _check_against_file(path, header, facts)
        state = "unchecked"
        if "header_crc" in meta:
            state = "ok" if meta["header_crc"] == str(header_checksum(meta)) else "mismatch"
        if state == "mismatch" and check_header:
            raise StoreFormatError(f"{path}: header does not match its checksum (edited after "
                                   "it was written); `terra verify` reports it")
        store = cls(path, header, readonly)
        store.header_state = state
        return store

    def _conn(self) -> sqlite3.Connection:
        """This thread's connection (made on first use)."""
        con = getattr(self._local, "con", None)
        if con is not None:
            return con
        if self._closed:
            raise StoreFormatError(f"{self.path}: store is closed")
        if self.readonly:
            con = sqlite3.connect(readonly_uri(self.path), uri=True, timeout=30,
                                  check_same_thread=False)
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
            block = decode_block(blob, expect=(bx, bz), expect_size=self.header.block_size)
        except BlobError as exc:
            raise CorruptBlockError(str(self.path), (bx, bz), str(exc)) from exc
        why = value_problem(block)
        if why is not None:
            raise CorruptBlockError(str(self.path), (bx, bz), why)
        return block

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

    def intact_block_ids(self) -> tuple[set[tuple[int, int]], set[tuple[int, int]]]:
        """(ids of blocks whose blob matches its checksum, ids of those that do not)."""
        good: set[tuple[int, int]] = set()
        bad: set[tuple[int, int]] = set()
        nb = self.header.blocks_per_side
        try:
            for bid, bx, bz, crc, blob in self._conn().execute(
                    "SELECT id, bx, bz, crc, data FROM blocks"):
                ok = (isinstance(blob, bytes) and isinstance(crc, int) and bid == bz * nb + bx
                      and checksum(blob) == crc)
                (good if ok else bad).add((bx, bz))
        except sqlite3.DatabaseError as exc:
            raise StoreFormatError(f"{self.path}: cannot read blocks ({exc})") from exc
        return good, bad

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


def identify_problem(path: Path) -> str | None:
    """Why `path` is not a terra world store (None if it is one), read without writing."""
    try:
        meta, _ = _identify(path)
    except StoreFormatError as exc:
        return str(exc).removeprefix(f"{path}: not a terra world store ").strip("()")
    missing = [k for k in HEADER_KEYS if k not in meta]
    return f"its header lacks {', '.join(missing)}" if missing else None


def _identify(path: Path) -> tuple[dict[str, str], tuple[int, ...]]:
    """Read the header and the block table's extent through a read-only connection.

    Returns (meta, (lowest block id, highest block id, block size of the first blob or -1)).
    Nothing is written: a foreign SQLite file stays exactly as it was.
    """
    try:
        con = sqlite3.connect(readonly_uri(path), uri=True, timeout=30)
    except sqlite3.Error as exc:
        raise StoreFormatError(f"{path}: not a terra world store ({exc})") from exc
    try:
        meta = {str(k): str(v) for k, v in con.execute("SELECT key, value FROM meta")}
        # the id is the rowid: its extremes come from the b-tree's edges, not a scan
        lo_id, hi_id = con.execute("SELECT MIN(id), MAX(id) FROM blocks").fetchone()
        head = con.execute("SELECT substr(data, 1, ?) FROM blocks LIMIT 1",
                           (_HEAD.size,)).fetchone()
    except sqlite3.DatabaseError as exc:
        raise StoreFormatError(f"{path}: not a terra world store ({exc})") from exc
    finally:
        con.close()
    n = -1
    if head is not None and isinstance(head[0], bytes) and len(head[0]) == _HEAD.size:
        magic, _cid, _level, n_blob, *_ = _HEAD.unpack(head[0])
        n = n_blob if magic == _MAGIC else -1
    ext = [v if isinstance(v, int) else 0 for v in (lo_id, hi_id)]
    return meta, (*ext, n)


def _check_against_file(path: Path, header: StoreHeader, facts: tuple[int, ...]) -> None:
    """Refuse a header that disagrees with the blocks the file holds, naming the field."""
    lo_id, hi_id, n_blob = facts
    nb = header.blocks_per_side
    if n_blob not in (-1, header.block_size):
        raise StoreFormatError(
            f"{path}: header field 'block_size' ({header.block_size}) disagrees with the "
            f"stored blocks, which are {n_blob}x{n_blob} vertices")
    if lo_id < 0 or hi_id >= nb * nb:  # ids are bz * nb + bx, so all lie in [0, nb^2)
        raise StoreFormatError(
            f"{path}: header field 'size' ({header.size}) with block size {header.block_size} "
            f"makes {nb}x{nb} blocks, but the file holds block id {hi_id if lo_id >= 0 else lo_id}"
            f" (of a larger world)")
    recipe_size = header.recipe.get("size")
    if isinstance(recipe_size, int) and recipe_size != header.size:
        raise StoreFormatError(
            f"{path}: header field 'size' ({header.size}) disagrees with the recipe's size "
            f"({recipe_size})")
