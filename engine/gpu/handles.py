"""Handles of the resources many features share: the lit image, the tone-mapped image and
the G-buffer.

Features wire passes through these (`reads=(HDR, DEPTH)`) instead of spelling resource
names; the names are what `terra graph`, `--view` and the menu show.
"""

from __future__ import annotations

from engine.gpu.resources import TextureHandle
from engine.layouts import GBUFFER_LAYOUT

__all__ = ["HDR", "LDR", "ALBEDO", "NORMAL", "MATERIAL", "DEPTH", "GBUFFER_HANDLES"]

HDR = TextureHandle("hdr")  # the lit HDR image (LIGHTING creates it, HDR_POST effects chain on it)
LDR = TextureHandle("ldr")  # the tone-mapped image (TONEMAP creates it), the graph's output
GBUFFER_HANDLES = {name: TextureHandle(name) for name, _ in GBUFFER_LAYOUT}
ALBEDO = GBUFFER_HANDLES["albedo"]
NORMAL = GBUFFER_HANDLES["normal"]
MATERIAL = GBUFFER_HANDLES["material"]
DEPTH = GBUFFER_HANDLES["depth"]
