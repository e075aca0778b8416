"""Texture images: safe path resolution under an asset root and size checks before decoding."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

from engine.errors import TerraError

__all__ = ["MAX_TEXTURE_SIZE", "PathRefused", "ImageRefused", "resolve_asset_path",
           "probe_image", "load_image"]

# Largest accepted width or height; anything bigger is refused from the header alone.
MAX_TEXTURE_SIZE = 8192


class PathRefused(TerraError):
    """A file reference leaves the asset root (`..` or an absolute path)."""


class ImageRefused(TerraError):
    """An image is too large or cannot be read."""


def resolve_asset_path(name: str, base: Path, root: Path, where: str) -> Path:
    """Resolve `name` (as written in a file) against `base`; refuse it outside `root`.

    `where` is the `file:line` prefix of the error message.
    """
    clean = name.strip().strip('"').replace("\\", "/")
    if not clean:
        raise PathRefused(f"{where}: empty file name")
    if clean.startswith("/") or (len(clean) > 1 and clean[1] == ":"):
        raise PathRefused(f"{where}: absolute path '{name}' refused (paths must stay under "
                          f"the asset root {root.name}/)")
    resolved = (base / clean).resolve()
    root_r = root.resolve()
    if resolved != root_r and root_r not in resolved.parents:
        raise PathRefused(f"{where}: path '{name}' leaves the asset root {root.name}/; refused")
    return resolved


def probe_image(path: Path, max_size: int = MAX_TEXTURE_SIZE) -> tuple[int, int]:
    """Read only the header of `path`; return (width, height) or raise `ImageRefused`."""
    try:
        with Image.open(path) as img:
            w, h = img.size
    except (OSError, ValueError, Image.DecompressionBombError) as exc:
        raise ImageRefused(f"{path.name}: not a readable image ({exc})") from exc
    if w > max_size or h > max_size or w < 1 or h < 1:
        raise ImageRefused(f"{path.name}: {w}x{h} image refused (limit {max_size}x{max_size})")
    return w, h


def load_image(path: Path, max_size: int = MAX_TEXTURE_SIZE) -> np.ndarray:
    """Decode `path` into uint8 RGBA [h, w, 4], rows bottom-up (OpenGL order).

    The size is checked from the header first; an oversized image is never decoded.
    """
    probe_image(path, max_size)
    try:
        with Image.open(path) as img:
            rgba = np.asarray(img.convert("RGBA"), dtype=np.uint8)
    except (OSError, ValueError) as exc:
        raise ImageRefused(f"{path.name}: cannot decode ({exc})") from exc
    return np.ascontiguousarray(rgba[::-1])
