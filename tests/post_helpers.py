"""Helpers of the post-chain tests: synthetic HDR sources, probes of intermediate targets."""

from __future__ import annotations

import numpy as np

from engine.gpu.resources import Stage, Target


def read_tex(tex) -> np.ndarray:
    """A texture's texels as float32 (h, w, c), bottom row first (GL order)."""
    dtype = {"f1": np.uint8, "f2": np.float16, "f4": np.float32}[tex.dtype]
    data = np.frombuffer(tex.read(), dtype=dtype).astype(np.float32)
    return data.reshape(tex.height, tex.width, tex.components)


def hdr_source(image: dict):
    """A feature creating `hdr` from image["hdr"] (float32 (h, w, 3), GL row order); the
    array may be replaced between frames."""
    def feature(app):
        def draw(ctx):
            rgb = np.asarray(image["hdr"], np.float32)
            rgba = np.concatenate([rgb, np.ones(rgb.shape[:2] + (1,), np.float32)], axis=-1)
            ctx.target("hdr").write(rgba.astype(np.float16).tobytes())

        app.graph.add_pass("test.hdr", draw, stage=Stage.LIGHTING,
                           writes=(Target("hdr", "rgba16f", clear=None),))
    return feature


def probe(name: str, stage: Stage, out: dict, slot: int = 0):
    """A feature whose side-effect pass copies resource `name` into out[name] each frame
    (after the pass creating it when that runs in `stage`, else at `slot`)."""
    def feature(app):
        def draw(ctx):
            out[name] = read_tex(ctx.texture(name))

        app.graph.add_pass(f"test.probe.{name}", draw, stage=stage, reads=(name,), slot=slot,
                           side_effect=True)
    return feature
