"""Generate a world tile by tile into a store: bounded memory, process pool or Dask, resumable.

A *tile* is `tile_blocks x tile_blocks` store blocks. Each tile task calls the generator for its
vertex window (`tile_fn(recipe, x0, z0, w, h)` -> arrays with `height`, `normal`, `material`;
by default `engine.terrain.generate_tile`, which is tile-exact), cuts the result into blocks and
encodes them, and returns the blobs; only the parent writes, one transaction per tile, so a tile
is either fully stored or absent. On restart, tiles whose blocks are all stored are skipped and
the rest regenerated -- the result equals an uninterrupted run. At most `2 x workers` tiles are
in flight, so memory stays bounded whatever the world size.

With `scheduler` (a Dask distributed address, e.g. ``tcp://host:8786``) the same tasks run on
that cluster instead of a local process pool.
"""

from __future__ import annotations

import ctypes
import json
import multiprocessing as mp
import os
import signal
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from engine.errors import TerraError
from engine.terrain import GENERATOR_REVISION, generate_tile

from .block import BlockData, StoreFormatError, StoreWriteError
from .codec import encode_block
from .lock import WriterLock
from .progress import ProgressBar
from .store import WorldStore, identify_problem

__all__ = ["GenResult", "generate_into_store", "tile_task", "recipe_dict"]

TileFn = Callable[[Any, int, int, int, int], Any]
Blobs = list[tuple[int, int, bytes]]
# where --scheduler's Dask comes from (pyproject's dist extra; make test and make bench have it)
DIST_EXTRA = "pip install 'terra[dist]' (or make bench)"


@dataclass(slots=True)
class GenResult:
    """What a worldgen run did: tiles generated now, tiles found done, seconds, file size,
    and how many stored blocks failed their checksum and were regenerated."""

    tiles_total: int
    tiles_done_before: int
    tiles_generated: int
    seconds: float
    file_bytes: int
    blocks_repaired: int = 0


def recipe_dict(recipe: Any) -> dict[str, Any]:
    """The recipe as a plain dict for the store header (`to_dict()` or a dict)."""
    if recipe is None:
        return {}
    d = recipe if isinstance(recipe, dict) else recipe.to_dict()
    return json.loads(json.dumps(d, sort_keys=True))  # as the header will read it back


def _default_tile_fn() -> TileFn:
    return generate_tile


def tile_task(tile_fn: TileFn | None, recipe: Any, codec: str, size: int, bs: int,
              tile_blocks: int, tx: int, tz: int) -> Blobs:
    """Generate tile (tx, tz) and return its blocks as encoded blobs (runs in a worker)."""
    fn = tile_fn or _default_tile_fn()
    span = tile_blocks * bs
    x0, z0 = tx * span, tz * span
    w, h = min(span, size - x0), min(span, size - z0)
    arrays = fn(recipe, x0, z0, w, h)
    if arrays.height.shape != (h, w):
        raise StoreFormatError(
            f"tile ({tx}, {tz}): generator returned {arrays.height.shape}, expected {(h, w)}"
        )
    out: Blobs = []
    for j in range(-(-h // bs)):
        for i in range(-(-w // bs)):
            sl = (slice(j * bs, (j + 1) * bs), slice(i * bs, (i + 1) * bs))
            block = BlockData(
                x0 // bs + i,
                z0 // bs + j,
                _pad(arrays.height[sl], bs),
                _pad(arrays.normal[sl], bs),
                _pad(arrays.material[sl], bs),
            )
            out.append((block.bx, block.bz, encode_block(block, codec)))
    return out


def _pad(a: np.ndarray, bs: int) -> np.ndarray:
    """Pad a partial edge block to bs x bs by repeating its last row/column."""
    ph, pw = bs - a.shape[0], bs - a.shape[1]
    if ph == 0 and pw == 0:
        return np.ascontiguousarray(a)
    pad = [(0, ph), (0, pw)] + [(0, 0)] * (a.ndim - 2)
    return np.pad(a, pad, mode="edge")


def _open_or_create(out: Path, size: int, bs: int, seed: int, recipe: dict, codec: str,
                    overwrite: bool) -> WorldStore:
    if out.exists() and not overwrite:
        store = WorldStore.open(out)
        h = store.header
        want: tuple[Any, ...] = (size, bs, seed, recipe, codec)
        have: tuple[Any, ...] = (h.size, h.block_size, h.seed, h.recipe, h.codec)
        if want != have:
            store.close()
            names = ("size", "block size", "seed", "recipe", "codec")
            diff = []
            for name, a, b in zip(names, have, want, strict=True):
                if name == "recipe" and isinstance(a, dict) and isinstance(b, dict) and a != b:
                    keys = sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
                    diff.append(f"recipe differs in {', '.join(keys)}")
                elif a != b:
                    diff.append(f"{name}: {a!r} != {b!r}")
            raise StoreFormatError(
                f"{out}: exists with a different world ({'; '.join(diff)}); pass --overwrite"
                " to replace it"
            )
        return store
    return WorldStore.create(out, size, bs, seed, recipe, codec, overwrite=overwrite)


def _tiles(size: int, bs: int, tb: int) -> list[tuple[int, int]]:
    nt = -(-size // (bs * tb))
    return [(tx, tz) for tz in range(nt) for tx in range(nt)]


def _tile_blocks(tile: tuple[int, int], size: int, bs: int, tb: int) -> Iterator[tuple[int, int]]:
    nb = -(-size // bs)
    for bz in range(tile[1] * tb, min(nb, tile[1] * tb + tb)):
        for bx in range(tile[0] * tb, min(nb, tile[0] * tb + tb)):
            yield (bx, bz)


def generate_into_store(
    out: str | Path,
    size: int,
    *,
    recipe: Any = None,
    seed: int = 0,
    block_size: int = 256,
    tile_blocks: int = 4,
    codec: str = "q16",
    workers: int | None = None,
    scheduler: str | None = None,
    tile_fn: TileFn | None = None,
    overwrite: bool = False,
    staging: str | Path | None = None,
    progress: bool = True,
    on_tile: Callable[[int, int], None] | None = None,
    connect_timeout: float = 30.0,
) -> GenResult:
    """Generate a `size x size` world into the store at `out`, resuming a partial one.

    `workers` = local processes (default: CPU count; 1 runs in this process); `scheduler` = a
    Dask address instead. `on_tile(done, total)` is called after each stored tile.
    `overwrite` replaces an existing world store (or empty file) -- anything else is refused
    -- by building the new one beside it and renaming it over when complete, so a failure
    keeps the old one. With `staging`, the world is built (and resumed) in that file and
    renamed onto `out` when complete. A stored block whose checksum fails is regenerated.
    """
    t0 = time.monotonic()
    out = Path(out)
    replace = overwrite and out.exists()
    # what identifying the old store adds beside it (SQLite's read-only open of a WAL
    # database leaves them), to take away again if the replacement fails
    added = [Path(str(out) + s) for s in ("-wal", "-shm") if not Path(str(out) + s).exists()]
    if replace:
        _check_replaceable(out)
    rdict = recipe_dict(recipe)
    client = _dask_client(scheduler, connect_timeout) if scheduler else None
    try:
        lock = WriterLock(out)
    except BaseException:
        if client is not None:
            client.close()
        raise
    fresh = staging is None and replace
    target: Path | None = None
    try:
        target = _fresh_name(out) if fresh else Path(staging) if staging is not None else out
        store = _open_or_create(target, size, block_size, seed, rdict, codec,
                                overwrite or fresh)
    except BaseException:
        if fresh and target is not None:
            _remove_store(target)
        lock.release()
        if client is not None:
            client.close()
        raise
    try:
        result = _generate(store, t0, size, recipe, block_size, tile_blocks, codec, workers,
                           client, tile_fn, progress, on_tile)
        store.close()
        if target != out:
            for suffix in ("-wal", "-shm"):  # the old store's; never paired with the new file
                Path(str(out) + suffix).unlink(missing_ok=True)
            os.replace(target, out)
        return result
    except StoreWriteError as exc:
        store.close()
        if not fresh:
            raise
        _remove_store(target)
        _remove_empty_sidecars(added)
        # the new world's temporary file is gone: nothing to resume, the old store stands
        raise StoreWriteError(f"{out}: cannot write the new world ({exc.__cause__ or exc}); "
                              "the old store is kept unchanged") from exc
    except BaseException:
        store.close()
        if fresh:
            _remove_store(target)
            _remove_empty_sidecars(added)
        raise
    finally:
        store.close()
        lock.release()
        if client is not None:
            client.close()


def _generate(store: WorldStore, t0: float, size: int, recipe: Any, block_size: int,
              tile_blocks: int, codec: str, workers: int | None, client: Any,
              tile_fn: TileFn | None, progress: bool,
              on_tile: Callable[[int, int], None] | None) -> GenResult:
    """Generate every tile not stored intact yet, then mark the store complete."""
    have, damaged = store.intact_block_ids()
    tiles = _tiles(size, block_size, tile_blocks)
    todo = [t for t in tiles if not all(b in have for b in
                                        _tile_blocks(t, size, block_size, tile_blocks))]
    done_before = len(tiles) - len(todo)
    if damaged:
        names = ", ".join(str(b) for b in sorted(damaged, key=lambda b: (b[1], b[0]))[:10])
        more = f" and {len(damaged) - 10} more" if len(damaged) > 10 else ""
        print(f"{store.path}: {len(damaged)} damaged block(s) fail their checksum and are "
              f"regenerated: {names}{more}", file=sys.stderr)
    if done_before and todo:
        print(f"resuming: {done_before} of {len(tiles)} tiles done", file=sys.stderr)
    bar = ProgressBar(len(tiles), "tiles", enabled=progress, start=done_before)
    args = (tile_fn, recipe, codec, size, block_size, tile_blocks)
    count = [done_before]

    def store_tile(blobs: Blobs) -> None:
        store.write_blobs(blobs)
        count[0] += 1
        bar.advance()
        if on_tile is not None:
            on_tile(count[0], len(tiles))

    try:
        if client is not None:
            _run_dask(client, args, todo, store_tile)
        elif (workers or os.cpu_count() or 1) <= 1:
            for tx, tz in todo:
                store_tile(tile_task(*args, tx, tz))
        else:
            _run_pool(workers or os.cpu_count() or 1, args, todo, store_tile)
    finally:
        bar.close()
    done: dict[str, object] = {"worldgen_complete": 1}
    if tile_fn is None:  # which generator made it (a cache made by another is not reused)
        done["generator_revision"] = GENERATOR_REVISION
    store.write_blobs([], meta=done)
    store.checkpoint()
    return GenResult(len(tiles), done_before, len(todo), time.monotonic() - t0,
                     store.file_bytes(), len(damaged))


def _check_replaceable(out: Path) -> None:
    """Refuse to overwrite anything but a world store or an empty file (it is left as it is)."""
    if not out.is_file():
        raise StoreFormatError(f"{out}: exists and is not a regular file; --overwrite replaces "
                               "only a world store")
    if out.stat().st_size == 0:
        return
    why = identify_problem(out)
    if why is not None:
        raise StoreFormatError(f"{out}: exists and is not a terra world store ({why}); "
                               "--overwrite replaces only a world store or an empty file, so "
                               "it is left untouched")


def _fresh_name(out: Path) -> Path:
    """A new, unused file name beside `out` to build a replacement in."""
    fd, name = tempfile.mkstemp(dir=out.parent, prefix=f".{out.name}-", suffix=".partial")
    os.close(fd)
    return Path(name)


def _remove_empty_sidecars(paths: list[Path]) -> None:
    """Remove SQLite's -wal/-shm files in `paths` unless the -wal holds pages."""
    if any(p.name.endswith("-wal") and p.exists() and p.stat().st_size > 0 for p in paths):
        return
    for p in paths:
        p.unlink(missing_ok=True)


def _remove_store(path: Path) -> None:
    for suffix in ("", "-wal", "-shm"):
        Path(str(path) + suffix).unlink(missing_ok=True)


def _run_pool(workers: int, args: tuple, todo: list, store_tile: Callable[[Blobs], None]) -> None:
    """Run tile tasks on a local process pool, at most 2 x workers in flight."""
    ctx = mp.get_context("spawn")  # no fork of a process that may hold threads and sqlite
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_die_with_parent,
                             initargs=(os.getpid(),)) as pool:
        pending: set = set()
        it = iter(todo)
        try:
            while True:
                while len(pending) < 2 * workers:
                    t = next(it, None)
                    if t is None:
                        break
                    pending.add(pool.submit(tile_task, *args, *t))
                if not pending:
                    break
                finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                for f in finished:
                    store_tile(f.result())
        except BaseException:
            # Ctrl-C/SIGTERM or a failed write: stop the running tiles now instead of waiting
            # for them (the executor has no public way to kill its workers). The futures are
            # left alone: the executor fails them itself, and cancelling them first makes its
            # manager thread raise InvalidStateError (CPython 3.11).
            procs = list((getattr(pool, "_processes", None) or {}).values())
            for proc in procs:
                proc.terminate()
            for proc in procs:
                proc.join(timeout=10)
            # A worker killed while sending its result leaves the executor's manager thread
            # waiting for the rest of that message, and this process holds the pipe's write
            # end too, so the read would never end and shutting the pool down would hang.
            # Closing our write end ends the read: the executor sees a broken pool and stops.
            writer = getattr(getattr(pool, "_result_queue", None), "_writer", None)
            if writer is not None:
                writer.close()
            raise


def _die_with_parent(parent: int) -> None:
    """Worker initializer: on Linux, have the kernel send SIGTERM when the parent dies."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGTERM))  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass  # not Linux: workers end when they find the parent's pipe closed
    if os.getppid() != parent:  # the parent died before the line above took effect
        os._exit(1)


HANDSHAKE_TIMEOUT = 5.0  # seconds a tcp:// scheduler has to send its first message
MAX_HANDSHAKE_BYTES = 1 << 20  # a scheduler's first message is a small dict


def _probe_scheduler(address: str, timeout: float) -> None:
    """Refuse a tcp:// address whose server does not greet like a Dask scheduler.

    A Dask listener writes its handshake (an 8-byte little-endian length, then that many
    bytes) as soon as it accepts. Anything else -- an HTTP server that waits for a
    request, a banner read as a length of exabytes -- would make Dask's client allocate
    what the length claims or wait forever, so it is turned away here.
    """
    import socket
    import struct
    from urllib.parse import urlsplit

    parts = urlsplit(address)
    if parts.scheme != "tcp" or not parts.hostname:
        return  # tls, ucx, ...: Dask's own connect checks those
    port = parts.port or 8786
    try:
        with socket.create_connection((parts.hostname, port), timeout=timeout) as sock:
            sock.settimeout(min(timeout, HANDSHAKE_TIMEOUT))
            head = b""
            while len(head) < 8:
                chunk = sock.recv(8 - len(head))
                if not chunk:
                    raise TerraError(f"{address} is not a Dask scheduler: it closed the "
                                     "connection without a handshake")
                head += chunk
    except TimeoutError:
        raise TerraError(f"{address} is not a Dask scheduler: it sent no handshake within "
                         f"{min(timeout, HANDSHAKE_TIMEOUT):g} s of connecting") from None
    except OSError as exc:
        raise TerraError(f"cannot reach Dask scheduler {address}: {exc}") from None
    (length,) = struct.unpack("<Q", head)
    if not 0 < length <= MAX_HANDSHAKE_BYTES:
        raise TerraError(f"{address} is not a Dask scheduler: its first message claims "
                         f"{length} bytes (a handshake is at most {MAX_HANDSHAKE_BYTES})")


def _dask_client(address: str, timeout: float) -> Any:
    """Connect to a Dask scheduler before anything is written (a wrong address leaves no store)."""
    try:
        from distributed import Client
    except ImportError as exc:  # dask is an optional dependency (the dist extra)
        raise TerraError(f"--scheduler needs Dask's distributed scheduler, which is not "
                         f"installed: {DIST_EXTRA}") from exc
    print(f"connecting to Dask scheduler {address} (timeout {timeout:g} s)", file=sys.stderr)
    _probe_scheduler(address, timeout)
    try:
        return Client(address, timeout=timeout)
    except (OSError, ValueError, TypeError) as exc:
        raise TerraError(f"cannot reach Dask scheduler {address}: {exc}") from exc
    except MemoryError:  # a length in its messages that no scheduler sends
        raise TerraError(f"{address} is not a Dask scheduler: a message it sent claims more "
                         "memory than there is") from None


def _run_dask(client: Any, args: tuple, todo: list, store_tile: Callable[[Blobs], None]) -> None:
    """Run tile tasks on a connected Dask cluster, a bounded number in flight."""
    from distributed import as_completed  # optional dependency (dask[distributed])

    limit = 2 * max(1, sum(client.nthreads().values()))
    it = iter(todo)
    first = [client.submit(tile_task, *args, *t, pure=False) for t in _take(it, limit)]
    ac = as_completed(first)
    try:
        for fut in ac:
            store_tile(fut.result())
            fut.release()
            for t in _take(it, 1):
                ac.add(client.submit(tile_task, *args, *t, pure=False))
    except BaseException:
        client.cancel(list(ac.futures))
        raise


def _take(it: Iterator, n: int) -> list:
    out = []
    for _ in range(n):
        t = next(it, None)
        if t is None:
            break
        out.append(t)
    return out
