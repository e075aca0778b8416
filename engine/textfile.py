"""Reading input files with bounds: regular files only, a size cap, UTF-8 or a clear error.

Every parser of user files (OBJ, MTL, replay, recipe) reads through here, so a
FIFO or a device cannot block it, `/dev/zero` cannot exhaust memory, and a
UTF-16 or binary file is one "unsupported encoding" error instead of thousands
of warnings.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from engine.errors import TerraError

__all__ = ["InputFileError", "read_bytes", "read_text", "decode_text", "MAX_INPUT_BYTES"]

MAX_INPUT_BYTES = 1 << 30  # no text input of this engine is anywhere near 1 GiB


class InputFileError(TerraError):
    """An input file is missing, not a regular file, too large or not UTF-8 text."""


def read_bytes(path: str | Path, what: str = "file", max_bytes: int = MAX_INPUT_BYTES) -> bytes:
    """The bytes of the regular file `path`, refusing FIFOs, devices, folders and huge files."""
    p = Path(path)
    try:
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))  # a FIFO must not block open
    except FileNotFoundError:
        raise InputFileError(f"{p}: cannot read {what}: no such file") from None
    except IsADirectoryError:
        raise InputFileError(f"{p}: is a directory; expected the {what}") from None
    except OSError as exc:
        raise InputFileError(f"{p}: cannot read {what} ({exc.strerror})") from None
    try:
        st = os.fstat(fd)
        if stat.S_ISDIR(st.st_mode):
            raise InputFileError(f"{p}: is a directory; expected the {what}")
        if not stat.S_ISREG(st.st_mode):
            raise InputFileError(f"{p}: not a regular file; the {what} must be a file on disk")
        if st.st_size > max_bytes:
            raise InputFileError(f"{p}: {st.st_size} bytes is larger than the {max_bytes}-byte "
                                 f"limit for the {what}")
        with os.fdopen(fd, "rb", closefd=True) as f:
            fd = -1
            data = f.read(max_bytes + 1)
    except OSError as exc:
        raise InputFileError(f"{p}: cannot read {what} ({exc.strerror})") from None
    finally:
        if fd >= 0:
            os.close(fd)
    if len(data) > max_bytes:  # grew while reading
        raise InputFileError(f"{p}: larger than the {max_bytes}-byte limit for the {what}")
    return data


def decode_text(data: bytes, label: str, what: str = "text file") -> str:
    """Decode UTF-8 (a BOM is dropped); UTF-16/32 and binary data are one clear error."""
    if data.startswith((b"\xff\xfe", b"\xfe\xff")) or b"\x00" in data[:4096]:
        raise InputFileError(f"{label}: unsupported encoding (not a UTF-8 {what}; "
                             "UTF-16 and binary files are refused)")
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputFileError(f"{label}: unsupported encoding (not a UTF-8 {what}: byte "
                             f"{exc.start} is invalid)") from None


def read_text(path: str | Path, what: str = "text file", max_bytes: int = MAX_INPUT_BYTES) -> str:
    """`read_bytes` then `decode_text`."""
    return decode_text(read_bytes(path, what, max_bytes), str(path), what)
