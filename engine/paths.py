"""Where the project's data folders live (shaders, kernels, assets)."""

from pathlib import Path

__all__ = ["ROOT", "SHADERS", "KERNELS", "ASSETS"]

ROOT = Path(__file__).resolve().parent.parent
SHADERS = ROOT / "shaders"
KERNELS = ROOT / "kernels"
ASSETS = ROOT / "assets"
