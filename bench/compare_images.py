"""Mean absolute error between two folders of PNG renders (the same names in both).

    python bench/compare_images.py BEFORE_DIR AFTER_DIR

prints one line per image: MAE in 1/255 units, max error, share of pixels that differ.
Used to show that a refactor of the renderer changes no picture.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from PIL import Image


def main(before: Path, after: Path) -> int:
    """Compare every PNG under `before` with its twin under `after`; worst MAE last."""
    worst = 0.0
    for a in sorted(before.rglob("*.png")):
        b = after / a.relative_to(before)
        x = np.asarray(Image.open(a).convert("RGB"), np.float64)
        y = np.asarray(Image.open(b).convert("RGB"), np.float64)
        diff = np.abs(x - y)
        worst = max(worst, diff.mean())
        print(f"{a.relative_to(before)}: MAE {diff.mean():.4f}/255, max {diff.max():.0f}, "
              f"{(diff.max(axis=-1) > 0).mean() * 100:.3f} % of pixels differ")
    print(f"worst MAE {worst:.4f}/255")
    return 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1]), Path(sys.argv[2])))
