"""Validation shared by the subcommands: numbers, input files, output paths, memory.

The number checkers are argparse `type=` functions, so a bad value is refused
while parsing, before any work or allocation. Path checks run in the handlers
(argparse also converts string defaults, and a check there must not create
folders for `--help`).
"""

from __future__ import annotations

import argparse
import math
import os
import re
import shutil
import stat
import tempfile
from collections.abc import Callable
from pathlib import Path

from engine.errors import TerraError
from engine.numbers import parse_float, parse_int
from engine.replay_checks import MAX_COORDINATE

__all__ = ["int_in", "float_in", "seed", "input_file", "output_file", "output_dir",
           "available_memory", "require_memory", "require_disk", "scheduler_address",
           "MAX_SEED"]

MAX_SEED = 2**32 - 1  # seeds feed numpy SeedSequence words and uint32 hashes


def int_in(lo: int, hi: int) -> Callable[[str], int]:
    """An argparse type: an integer in [lo, hi] ('1e9', '3.0' and '1_000' are refused)."""

    def parse(text: str) -> int:
        try:
            value = parse_int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"{value} is out of range ({lo}..{hi})")
        return value

    parse.__name__ = "integer"
    return parse


def float_in(lo: float, hi: float) -> Callable[[str], float]:
    """An argparse type: a finite number in [lo, hi]."""

    def parse(text: str) -> float:
        try:
            value = parse_float(text, nonfinite=True)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"{value:g} is out of range ({lo:g}..{hi:g})")
        return value

    parse.__name__ = "number"
    return parse


seed = int_in(0, MAX_SEED)


def point3(text: str) -> tuple[float, float, float]:
    """An argparse type: `X,Y,Z`, three finite numbers within ±MAX_COORDINATE metres."""
    parts = text.split(",")
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(f"expected X,Y,Z (three numbers), got {text!r}")
    coordinate = float_in(-MAX_COORDINATE, MAX_COORDINATE)
    x, y, z = (coordinate(p.strip()) for p in parts)
    return (x, y, z)


def look_target(text: str) -> tuple[float, float, float] | str:
    """An argparse type: `X,Y,Z` (a point to look at) or `sun`."""
    return "sun" if text.strip() == "sun" else point3(text)


def input_file(path: str | Path, what: str) -> Path:
    """`path` if it is a readable regular file; a `TerraError` naming `what` otherwise.

    FIFOs, devices and folders are refused: reading them can block forever or never end.
    """
    p = Path(path)
    try:
        st = p.stat()
    except FileNotFoundError:
        raise TerraError(f"{what} {p}: no such file") from None
    except OSError as exc:
        raise TerraError(f"{what} {p}: {exc.strerror}") from None
    if stat.S_ISDIR(st.st_mode):
        raise TerraError(f"{what} {p}: is a directory, expected a file")
    if not stat.S_ISREG(st.st_mode):
        raise TerraError(f"{what} {p}: not a regular file")
    if not os.access(p, os.R_OK):
        raise TerraError(f"{what} {p}: permission denied")
    return p


def _writable_folder(folder: Path, what: str, target: Path) -> None:
    """Create `folder` if missing and prove a file can be made in it."""
    for parent in (folder, *folder.parents):
        if parent.exists():
            if not parent.is_dir():
                raise TerraError(f"{what} {target}: {parent} is a file, not a folder")
            break
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".terra-probe-"):
            pass
    except OSError as exc:
        raise TerraError(f"{what} {target}: cannot write in {folder} "
                         f"({exc.strerror or exc})") from None


def output_file(path: str | Path, what: str, suffixes: tuple[str, ...] = ()) -> Path:
    """Check an output file path up front: right suffix, not a folder, parent writable.

    A missing parent folder is created. Returns the path.
    """
    p = Path(path)
    if suffixes and p.suffix.lower() not in suffixes:
        raise TerraError(f"{what} {p}: expected a {' or '.join(suffixes)} file")
    if p.is_dir():
        raise TerraError(f"{what} {p}: is a directory, expected a file")
    if p.exists() and not p.is_file():
        raise TerraError(f"{what} {p}: exists and is not a regular file")
    _writable_folder(p.parent, what, p)
    return p


def output_dir(path: str | Path, what: str) -> Path:
    """Check (and create) an output folder; an existing file there is an error."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise TerraError(f"{what} {p}: exists and is not a folder")
    _writable_folder(p, what, p)
    return p


def available_memory() -> int:
    """Bytes of memory available to a new allocation (MemAvailable; physical memory otherwise)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return 8 << 30


def require_memory(nbytes: float, what: str) -> None:
    """Refuse work whose estimated memory `nbytes` exceeds what is available."""
    avail = available_memory()
    if nbytes > avail:
        raise TerraError(f"{what} needs about {nbytes / 2**30:.1f} GiB of memory, "
                         f"{avail / 2**30:.1f} GiB available")


def require_disk(nbytes: float, path: str | Path, what: str) -> None:
    """Refuse work whose estimated output `nbytes` exceeds the free space where `path` goes."""
    folder = Path(path).parent
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    try:
        free = shutil.disk_usage(folder).free
    except OSError:
        return  # no figure to check against: the write itself reports a full disk
    if nbytes > free:
        raise TerraError(f"{what} needs about {_bytes(nbytes)} of disk, {_bytes(free)} free "
                         f"in {folder}")


def _bytes(n: float) -> str:
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if n >= scale:
            return f"{n / scale:.1f} {unit}"
    return f"{n / 1e6:.2f} MB"


_ADDRESS = re.compile(r"^(tcp|tls|inproc|ucx|ws|wss)://[^\s/:]+(:\d{1,5})?(/\S*)?$")


def scheduler_address(text: str) -> str:
    """An argparse type: a Dask scheduler address like tcp://host:8786."""
    if not _ADDRESS.match(text):
        raise argparse.ArgumentTypeError(
            f"expected a scheduler address like tcp://host:8786, got {text!r}")
    return text
