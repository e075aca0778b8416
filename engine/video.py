"""Encoding RGB frames to an H.264 .mp4 with the ffmpeg that imageio-ffmpeg ships.

ffmpeg is driven directly (not through imageio's writer) so that its exit status and
its error text are seen: imageio lets ffmpeg print to the terminal and ignores its exit
status, so a full disk or a rejected frame size gave a broken file and exit 0. Here a
failure is one `VideoError` naming ffmpeg's own cause (such as "No space left on device"),
and a finished file is checked to be a complete MP4 (its boxes span the file and one
is the `moov` index a player needs) before a caller renames it into place.
"""

from __future__ import annotations

import contextlib
import errno
import os
import struct
import subprocess
import threading
from collections import deque
from pathlib import Path
from typing import IO, Any

import numpy as np

from engine.errors import TerraError

__all__ = ["VideoError", "VideoWriter", "check_mp4", "even_size"]

_STRERRORS = tuple(os.strerror(n) for n in sorted(errno.errorcode) if n)


class VideoError(TerraError):
    """The encoder failed or left an incomplete file; the message is the cause, one line."""


def even_size(width: int, height: int) -> tuple[int, int]:
    """The frame size the H.264 encoder takes: each side rounded up to even."""
    return width + width % 2, height + height % 2


def _pad_even(img: np.ndarray) -> np.ndarray:
    h, w = img.shape[:2]
    if w % 2 == 0 and h % 2 == 0:
        return img
    return np.pad(img, ((0, h % 2), (0, w % 2), (0, 0)), mode="edge")


def _cause(lines: list[str]) -> str:
    """The line of ffmpeg's error output that names the cause, shortened to its reason."""
    for line in lines:
        for text in _STRERRORS:
            if text in line:
                return text
    for line in reversed(lines):
        line = line.strip()
        if line:
            return line.split("] ", 1)[-1][:200]
    return "ffmpeg gave no reason"


def check_mp4(path: str | Path) -> None:
    """Raise VideoError unless `path` is a whole MP4: top-level boxes span it, moov among them."""
    path = Path(path)
    size = path.stat().st_size
    kinds = []
    with open(path, "rb") as f:
        at = 0
        while at < size:
            f.seek(at)
            head = f.read(16)
            if len(head) < 8:
                raise VideoError(f"incomplete video ({size} bytes, a box cut short at byte {at})")
            length, kind = struct.unpack(">I4s", head[:8])
            if length == 1 and len(head) == 16:
                length = struct.unpack(">Q", head[8:16])[0]
            elif length == 0:
                length = size - at
            if length < 8 or at + length > size:
                raise VideoError(f"incomplete video ({size} bytes, a box cut short at byte {at})")
            kinds.append(kind)
            at += length
    if b"moov" not in kinds:
        raise VideoError(f"incomplete video ({size} bytes, no moov index)")


class VideoWriter:
    """Frames in, an .mp4 out at `fps` (H.264 at constant rate factor `crf`); `close()`
    raises VideoError on any failure.

    Odd frame sizes are padded by one edge row or column to the even size H.264 needs
    (`even_size`); callers say so to the user up front.
    """

    def __init__(self, path: str | Path, fps: float, crf: int = 20) -> None:
        try:
            import imageio_ffmpeg  # optional: only .mp4 output needs it
        except ImportError:
            raise TerraError("writing .mp4 needs imageio-ffmpeg (pip install imageio-ffmpeg)") from None
        self.path, self.fps, self.crf = Path(path), fps, crf
        self._exe = imageio_ffmpeg.get_ffmpeg_exe()
        self._proc: subprocess.Popen[bytes] | None = None
        self._size: tuple[int, int] | None = None
        self._errors: deque[str] = deque(maxlen=200)
        self._reader: threading.Thread | None = None
        self.frames = 0

    def _start(self, width: int, height: int) -> None:
        cmd = [self._exe, "-y", "-nostdin", "-hide_banner", "-loglevel", "error",
               "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{width}x{height}",
               "-r", f"{self.fps:.6g}", "-i", "-", "-an", "-vcodec", "libx264",
               "-pix_fmt", "yuv420p", "-crf", str(self.crf), "-f", "mp4", str(self.path)]
        try:
            self._proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                          stderr=subprocess.PIPE,
                                          start_new_session=True)  # Ctrl-C reaches us, not it
        except OSError as exc:
            raise VideoError(f"cannot start ffmpeg ({exc.strerror or exc})") from None
        self._size = (width, height)
        stderr = self._proc.stderr
        assert stderr is not None
        self._reader = threading.Thread(target=self._read_errors, args=(stderr,), daemon=True)
        self._reader.start()

    def _read_errors(self, stream: IO[bytes]) -> None:
        for raw in stream:
            self._errors.append(raw.decode("utf-8", "replace").rstrip())

    def append(self, img: np.ndarray) -> None:
        """Encode one RGB (h, w, 3) uint8 frame; every frame must have the first one's size."""
        img = _pad_even(np.ascontiguousarray(img[..., :3], dtype=np.uint8))
        h, w = img.shape[:2]
        if self._proc is None:
            self._start(w, h)
        elif (w, h) != self._size:
            raise VideoError(f"frame {self.frames} is {w}x{h}, the video is "
                             f"{self._size[0]}x{self._size[1]}")  # type: ignore[index]
        assert self._proc is not None and self._proc.stdin is not None
        try:
            self._proc.stdin.write(img.tobytes())
        except OSError:  # ffmpeg stopped (a broken pipe): its own error says why
            self._proc.stdin = None
            raise self._failure() from None
        self.frames += 1

    def _failure(self) -> VideoError:
        assert self._proc is not None
        self._proc.wait()
        if self._reader is not None:
            self._reader.join(timeout=5)
        return VideoError(_cause(list(self._errors)))

    def close(self) -> None:
        """Finish the file: wait for ffmpeg, check its status and the file; raise VideoError."""
        if self._proc is None:
            raise VideoError("no frames were written")
        proc = self._proc
        with contextlib.suppress(OSError):  # a broken pipe: the exit status says more
            if proc.stdin is not None:
                proc.stdin.close()
        proc.stdin = None
        if proc.wait() != 0:
            raise self._failure()
        if self._reader is not None:
            self._reader.join(timeout=5)
        check_mp4(self.path)

    def abort(self) -> None:
        """Stop ffmpeg without finishing the file (an error or Ctrl-C upstream)."""
        proc = self._proc
        if proc is None:
            return
        proc.kill()
        with contextlib.suppress(OSError):
            if proc.stdin is not None:
                proc.stdin.close()
        proc.wait()

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(self, kind: Any, exc: Any, tb: Any) -> None:
        if kind is None:
            self.close()
        else:
            self.abort()

