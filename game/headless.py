"""Headless rendering of the demo along the default camera path: PNG frames or a video."""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from engine.errors import TerraError

__all__ = ["render_frames", "write_outputs"]


def render_frames(app: Any, frames: int, ticks_per_frame: int = 10,
                  on_frame: Callable[[int, np.ndarray], None] | None = None) -> list[np.ndarray]:
    """Render `frames` frames, `ticks_per_frame` simulation ticks apart; return RGB arrays."""
    app.start()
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
    from PIL import Image

    out = Path(out)
    if out.suffix.lower() == ".mp4":
        try:
            import imageio.v2 as imageio
        except ImportError:
            raise TerraError("writing .mp4 needs imageio and imageio-ffmpeg "
                             "(pip install imageio imageio-ffmpeg)") from None
        out.parent.mkdir(parents=True, exist_ok=True)
        with imageio.get_writer(out, fps=fps, codec="libx264", quality=7,
                                macro_block_size=1) as writer:
            for img in images:
                writer.append_data(img)
        return [out]
    if out.suffix.lower() == ".png":
        if len(images) != 1:
            print(f"terra: writing only the last of {len(images)} frames to {out}", file=sys.stderr)
        out.parent.mkdir(parents=True, exist_ok=True)
        Image.fromarray(images[-1]).save(out)
        return [out]
    if out.suffix:
        raise TerraError(f"--out {out}: give a directory, a .png file or an .mp4 file")
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for i, img in enumerate(images):
        path = out / f"frame_{i:04d}.png"
        Image.fromarray(img).save(path)
        paths.append(path)
    return paths
