"""Headless rendering of the demo along the default camera path: PNG frames or a video."""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
from PIL import Image

from engine.app import App
from engine.atomic import atomic_path
from engine.errors import TerraError

__all__ = ["render_frames", "write_outputs", "FrameWriter"]


def render_frames(app: App, frames: int, ticks_per_frame: int = 10,
                  on_frame: Callable[[int, np.ndarray], None] | None = None) -> list[np.ndarray]:
    """Render `frames` frames, `ticks_per_frame` simulation ticks apart; return RGB arrays."""
    app.start()
    if app.runtime is None:
        raise TerraError("rendering frames needs an app with a GL context")
    images = []
    for i in range(frames):
        app.run_ticks(ticks_per_frame)  # all of them: a live frame would cap the catch-up
        app.frame(0.0)
        img = np.ascontiguousarray(app.runtime.read_output()[..., :3])
        images.append(img)
        if on_frame:
            on_frame(i, img)
    return images


def write_outputs(images: list[np.ndarray], out: Path, fps: float = 30) -> list[Path]:
    """Write images to `out`: a directory (frame_0000.png ...), one .png, or an .mp4 video."""
    out = Path(out)
    if out.suffix.lower() == ".png" and len(images) != 1:
        print(f"terra: writing only the last of {len(images)} frames to {out}", file=sys.stderr)
        images = images[-1:]
    with FrameWriter(out, fps) as writer:
        for img in images:
            writer.add(img)
    return writer.paths


class FrameWriter:
    """Writes frames one at a time as they are rendered (no list of every frame in memory):
    PNGs into a directory, the last frame to a .png, or an .mp4 at `fps` frames a second."""

    def __init__(self, out: Path, fps: float = 30) -> None:
        out = Path(out)
        suffix = out.suffix.lower()
        if suffix not in ("", ".png", ".mp4"):
            raise TerraError(f"--out {out}: give a directory, a .png file or an .mp4 file")
        self.out, self.fps, self.kind = out, fps, suffix or "dir"
        self.paths: list[Path] = []
        self.count = 0
        self._video: Any = None
        self._last: np.ndarray | None = None
        self._existed = out.exists()

    def __enter__(self) -> FrameWriter:
        if self.kind == ".mp4":
            from engine.video import VideoWriter

            self._atomic = atomic_path(self.out)
            tmp = self._atomic.__enter__()
            try:
                self._video = VideoWriter(tmp, self.fps)
            except BaseException as exc:
                self._atomic.__exit__(type(exc), exc, None)
                raise
        elif self.kind == "dir":
            self.out.mkdir(parents=True, exist_ok=True)
        return self

    def _video_error(self, exc: BaseException) -> TerraError:
        text = str(exc).strip()
        return TerraError(f"--out {self.out}: cannot write the video "
                          f"({text.splitlines()[-1] if text else repr(exc)}); "
                          f"{'the file there is unchanged' if self._existed else 'no file written'}")

    def add(self, img: np.ndarray) -> None:
        """Write (or, for a .png, keep) one RGB frame."""
        if self.kind == ".mp4":
            from engine.video import even_size

            h, w = img.shape[:2]
            if self.count == 0 and even_size(w, h) != (w, h):
                ew, eh = even_size(w, h)
                print(f"terra: {self.out}: padding the {w}x{h} frames to {ew}x{eh} "
                      "for the H.264 encoder (it needs even sides)", file=sys.stderr)
            try:
                self._video.append(img)
            except TerraError as exc:
                raise self._video_error(exc) from None
        elif self.kind == ".png":
            self._last = img
        else:
            path = self.out / f"frame_{self.count:04d}.png"
            with atomic_path(path) as tmp:
                Image.fromarray(img).save(tmp)
            self.paths.append(path)
        self.count += 1

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if self.kind == ".mp4":
            try:
                if exc is None:
                    self._video.close()  # ffmpeg finished and the file is a whole MP4
                else:
                    self._video.abort()
            except TerraError as err:
                self._atomic.__exit__(type(err), err, None)
                raise self._video_error(err) from None
            except BaseException as err:  # Ctrl-C while ffmpeg finishes
                self._video.abort()
                self._atomic.__exit__(type(err), err, None)
                raise
            self._atomic.__exit__(kind, exc, tb)  # renamed into place only when all went well
            if exc is None:
                self.paths = [self.out]
        elif self.kind == ".png" and exc is None and self._last is not None:
            with atomic_path(self.out) as tmp:
                Image.fromarray(self._last).save(tmp)
            self.paths = [self.out]
