"""Headless rendering of the demo along the default camera path: PNG frames or a video."""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
from PIL import Image

from engine.app import App
from engine.atomic import atomic_path
from engine.errors import TerraError

__all__ = ["render_frames", "write_outputs"]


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


def write_outputs(images: list[np.ndarray], out: Path, fps: int = 30) -> list[Path]:
    """Write images to `out`: a directory (frame_0000.png ...), one .png, or an .mp4 video."""

    out = Path(out)
    if out.suffix.lower() == ".mp4":
        try:
            import imageio.v2 as imageio  # optional: only .mp4 output needs it
        except ImportError:
            raise TerraError("writing .mp4 needs imageio and imageio-ffmpeg "
                             "(pip install imageio imageio-ffmpeg)") from None
        try:
            with atomic_path(out) as tmp, imageio.get_writer(
                    tmp, fps=fps, codec="libx264", quality=7, macro_block_size=1) as writer:
                for img in images:
                    writer.append_data(img)  # type: ignore[attr-defined]  # a v2 Writer
        except (OSError, RuntimeError, ValueError) as exc:  # ffmpeg failing to start or write
            raise TerraError(f"--out {out}: cannot write the video "
                             f"({str(exc).strip().splitlines()[-1] if str(exc).strip() else exc!r})"
                             ) from None
        return [out]
    if out.suffix.lower() == ".png":
        if len(images) != 1:
            print(f"terra: writing only the last of {len(images)} frames to {out}", file=sys.stderr)
        with atomic_path(out) as tmp:
            Image.fromarray(images[-1]).save(tmp)
        return [out]
    if out.suffix:
        raise TerraError(f"--out {out}: give a directory, a .png file or an .mp4 file")
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for i, img in enumerate(images):
        path = out / f"frame_{i:04d}.png"
        with atomic_path(path) as tmp:
            Image.fromarray(img).save(tmp)
        paths.append(path)
    return paths
