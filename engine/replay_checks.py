"""What a replay file may ask for: mods by name and content hash, config values in range.

A replay never executes code it carries. Mods are recorded as
`{"name", "path", "sha256"}`; replaying loads them only when the user passes
`--allow-mods`, and only files whose SHA-256 matches the recording. Config
values that size work (world size, clipmap, ring) are checked against ranges
before anything is built.
"""

from __future__ import annotations

import hashlib
import math
import re
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from engine.errors import TerraError
from engine.numbers import parse_float

__all__ = ["ReplayModError", "mod_digest", "describe_mods", "resolve_mods", "check_config",
           "check_event", "check_hash_every", "MAX_HASH_EVERY"]

_HEX64 = re.compile(r"^[0-9a-f]{64}$")
_KEY_NAME = re.compile(r"^[A-Za-z0-9_]{1,32}$")
MAX_MOVE = 1e5  # pixels of mouse motion in one event
MAX_HASH_EVERY = 3600  # ticks between hash lines (a minute at 60 Hz): see check_hash_every
MAX_CLIPMAP_N = 511  # vertices per clipmap level side (2^k - 1)
MAX_CLIPMAP_LEVELS = 10
MAX_CLIPMAP_REACH = 65536  # world cells across the coarsest level: n * 2^(levels - 1)
MAX_CLIPMAP_BYTES = 256 << 20  # level textures: levels * (n + 1)^2 texels
_CLIPMAP_TEXEL_BYTES = 16  # height, normal and material per texel, with slack


class ReplayModError(TerraError):
    """A replay's mods cannot be loaded safely (not allowed, missing, or changed)."""


def mod_digest(path: str | Path) -> str:
    """SHA-256 (hex) of a mod file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def describe_mods(paths: Iterable[str | Path]) -> list[dict[str, str]]:
    """The recording entries of mod files: name (file stem), path as given, sha256."""
    return [{"name": Path(p).stem, "path": str(p), "sha256": mod_digest(p)} for p in paths]


def _entries(mods: Any) -> list[dict[str, str]]:
    if not isinstance(mods, list):
        raise ReplayModError("config 'mods' must be a list")
    out = []
    for m in mods:
        if isinstance(m, str):
            raise ReplayModError(f"mod {m!r} was recorded without a content hash (an older "
                                 "terra); record the replay again")
        if (not isinstance(m, dict) or not isinstance(m.get("name"), str)
                or not isinstance(m.get("sha256"), str) or not _HEX64.match(m["sha256"])
                or not isinstance(m.get("path", ""), str)):
            raise ReplayModError(f"malformed mod entry {m!r} (expected name, path, sha256)")
        out.append(m)
    return out


def resolve_mods(mods: Any, allow: bool, supplied: Sequence[str | Path] = ()) -> list[Path]:
    """The mod files to load for a replay's recorded `mods`, after every check passed.

    Without `allow`, a replay that names mods is refused. A mod is looked up first among
    `supplied` files of the same name, then at its recorded path; the file's name must be
    the recorded name (a recording cannot pass another file off under a harmless name) and
    its SHA-256 must match.
    """
    entries = _entries(mods)
    if not entries:
        return []
    names = ", ".join(e["name"] for e in entries)
    if not allow:
        raise ReplayModError(f"the recording was made with mod(s) {names}; a replay does not "
                             "run code it names unless you pass --allow-mods (files must match "
                             "the recorded SHA-256)")
    by_name = {Path(p).stem: Path(p) for p in supplied}
    out = []
    for e in entries:
        path = by_name.get(e["name"]) or (Path(e["path"]) if e.get("path") else None)
        if path is None or not path.is_file():
            raise ReplayModError(f"mod {e['name']!r}: file {path} not found; give it with "
                                 "--mod FILE")
        if path.stem != e["name"]:
            # the name is half of the identity: a recording cannot label another file
            raise ReplayModError(f"mod {e['name']!r}: the recorded path {path} is a file "
                                 f"named {path.name!r}, not {e['name']}.py; refusing to load "
                                 "it (give the mod with --mod FILE)")
        got = mod_digest(path)
        if got != e["sha256"]:
            raise ReplayModError(f"mod {e['name']!r}: {path} has SHA-256 {got[:12]}..., the "
                                 f"recording has {e['sha256'][:12]}...; refusing to load it")
        out.append(path)
    return out


MAX_COORDINATE = 1e6  # metres (--pos, --look-at): a world of 1,048,577 vertices at 1 m and more

# key -> (type, lo, hi); None bounds mean any value of the type
_CONFIG_RANGES: dict[str, tuple[type | tuple[type, ...], float | None, float | None]] = {
    "world_size": (int, 3, 8193),
    "mesh_size": (int, 3, 2049),
    "spacing": ((int, float), 0.01, 100.0),
    "clipmap_n": (int, 15, MAX_CLIPMAP_N),
    "clipmap_levels": (int, 1, MAX_CLIPMAP_LEVELS),
    "ring": (int, 1, 255),
    "time_of_day": ((int, float), 0.0, 1.0),
    "stream_sync": (bool, None, None),
    "scene": (str, None, None),
    "world": (str, None, None),
    "world_cache": (str, None, None),
    "input_script": (str, None, None),
    "camera": (str, None, None),
}


def check_config(config: dict[str, Any]) -> None:
    """Raise `TerraError` for a recorded config value of the wrong type or out of range."""
    for key, (typ, lo, hi) in _CONFIG_RANGES.items():
        if key not in config or config[key] is None:
            continue
        v = config[key]
        if not isinstance(v, typ) or (typ is not bool and isinstance(v, bool)):
            raise TerraError(f"config {key!r}: unexpected value {v!r}")
        num = float(v) if isinstance(v, int | float) else math.nan
        if lo is not None and hi is not None and (not math.isfinite(num) or not lo <= num <= hi):
            raise TerraError(f"config {key!r}: {v!r} is out of range ({lo}..{hi})")
    for key in ("camera_pos", "camera_look_at"):
        v = config.get(key)
        if v is None or (key == "camera_look_at" and v == "sun"):
            continue
        if not (isinstance(v, list) and len(v) == 3 and all(
                isinstance(c, int | float) and not isinstance(c, bool) and math.isfinite(c)
                and abs(c) <= MAX_COORDINATE for c in v)):
            sun = " or 'sun'" if key == "camera_look_at" else ""
            raise TerraError(f"config {key!r}: expected three finite numbers within "
                             f"±{MAX_COORDINATE:g} m{sun}, got {str(v)[:60]}")
    _check_clipmap(config)
    bv = config.get("buffer_view")
    if bv is not None and (not isinstance(bv, list) or not all(isinstance(n, str) for n in bv)):
        raise TerraError("config 'buffer_view': expected a list of names")


def _check_clipmap(config: dict[str, Any]) -> None:
    """The clipmap's size as a whole: each value in range can still multiply into a view
    of millions of cells and a ring of blocks that grows without end."""
    n, levels = config.get("clipmap_n"), config.get("clipmap_levels")
    if n is not None and (n + 1) & n:
        raise TerraError(f"config 'clipmap_n': {n} must be 2^k - 1 (15, 31, 63, ..., "
                         f"{MAX_CLIPMAP_N})")
    if n is None or levels is None:
        return
    reach = n * (1 << (levels - 1))
    if reach > MAX_CLIPMAP_REACH:
        raise TerraError(f"config 'clipmap_n' x 2^('clipmap_levels' - 1): {n} x "
                         f"2^{levels - 1} = {reach} cells across the coarsest level is over "
                         f"the {MAX_CLIPMAP_REACH} limit")
    nbytes = levels * (n + 1) ** 2 * _CLIPMAP_TEXEL_BYTES
    if nbytes > MAX_CLIPMAP_BYTES:
        raise TerraError(f"config 'clipmap_n', 'clipmap_levels': {levels} levels of "
                         f"{n + 1}^2 texels need about {nbytes >> 20} MiB, over the "
                         f"{MAX_CLIPMAP_BYTES >> 20} MiB limit")


def check_hash_every(n: int) -> None:
    """Raise ValueError unless 1 <= n <= MAX_HASH_EVERY.

    A replay stops at the first tick whose hash line is missing, so this spacing bounds
    the ticks a file can make a replay run beyond what its hash lines cover: a header of
    10 M ticks with one hash at the end is refused instead of running for hours.
    """
    if not 1 <= n <= MAX_HASH_EVERY:
        raise ValueError(f"hash-every must be 1..{MAX_HASH_EVERY}")


def check_event(items: Sequence[str]) -> tuple[str, ...]:
    """Validate one recorded input event; raise ValueError saying what is wrong."""
    kind = items[0]
    if kind == "key":
        if len(items) != 3 or items[2] not in ("press", "release"):
            raise ValueError("a key event is 'key NAME press|release'")
        if not _KEY_NAME.match(items[1]):
            raise ValueError(f"bad key name {items[1][:40]!r}")
    elif kind == "move":
        if len(items) != 3:
            raise ValueError("a move event is 'move DX DY'")
        for v in items[1:]:
            x = parse_float(v, nonfinite=True)  # ValueError for 'abc' or '1_0'
            if not math.isfinite(x) or abs(x) > MAX_MOVE:
                raise ValueError(f"mouse motion {v!r} is not a finite number within ±{MAX_MOVE:g}")
    else:
        raise ValueError(f"unknown event type {kind[:40]!r}")
    return tuple(items)
