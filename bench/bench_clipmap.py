"""Clipmap figures, one run, same view and resolution (headless GL; medians).

1. triangles per frame for 1,025^2, 4,097^2 and 16,385^2 worlds (should stay constant);
2. frame time of the clipmap vs drawing the full-resolution mesh of the 4,097^2 world
   (a one-level grid of spacing 1 over the whole world, no culling, same shaders);
3. mean absolute pixel error of the clipmap image against that full-resolution image;
4. bytes uploaded per frame while flying vs a full re-upload of every level;
5. the terrain pass sampling every splat layer vs the CLIPMAP_SPLAT_TAPS of largest weight
   (frames alternate, the shader rebuilt between them), and how many pixels differ.

Run: PYTHONPATH=. python bench/bench_clipmap.py [--n 255 --levels 5 --size 320x180] [--smoke]
"""

from __future__ import annotations

import argparse
import statistics
import time

import esper
import numpy as np
from common import parse_args

import engine.layouts
from engine.app import App
from engine.components import Camera, Sun
from engine.gpu.context import create_headless_context
from engine.terrain.clipmap import ArrayHeightSource, ClipmapConfig, FunctionHeightSource
from game.scene import core
from systems.clipmap import clipmap
from systems.clipmap_draw import BYTES_PER_TEXEL


def terrain(x: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Hills, ridges and fine detail in metres (x, z in metres)."""
    h = 90 * np.sin(x / 410.0) * np.cos(z / 330.0) + 35 * np.sin((x + 0.6 * z) / 130.0)
    h = h + 12 * np.cos(x / 47.0 - z / 61.0) + 2.5 * np.sin(x / 7.1) * np.cos(z / 9.3)
    return h


def make_app(gl, source, cfg: ClipmapConfig, size, position, culling=True) -> tuple[App, object]:
    """An app with the core systems, one clipmap and a camera."""
    app = App(gl=gl, output_size=size)
    app.use(core)
    clip = clipmap(app, source, cfg, culling=culling)
    esper.create_entity(Camera(position=position, yaw=0.4, pitch=-0.22, far=6000.0))
    esper.create_entity(Sun(time_of_day=0.4))
    app.start()
    return app, clip


def time_pass(app: App) -> list[float]:
    """Record the fenced wall time of every `gbuffer.clipmap` pass execution (seconds)."""
    decl = app.graph.get_pass("gbuffer.clipmap")
    draw, times = decl.execute, []

    def timed(ctx) -> None:
        ctx.gl.finish()
        t = time.perf_counter()
        draw(ctx)
        ctx.gl.finish()
        times.append(time.perf_counter() - t)

    decl.execute = timed  # the runtime calls the declaration's callback at run time
    return times


def splat_taps(app: App, times: list[float],
               frames: int) -> dict[int, tuple[list[float], np.ndarray]]:
    """Per count of splat taps (every layer, the default) the pass times (from `times`, which
    `time_pass` fills) and the last image; frames alternate, the program rebuilt between."""
    default = engine.layouts.CLIPMAP_SPLAT_TAPS
    prog = app.system("clipmap_draw").program  # type: ignore[attr-defined]
    counts = (engine.layouts.CLIPMAP_SPLAT_LAYERS, default)
    out: dict[int, tuple[list[float], np.ndarray]] = {}
    try:
        for _ in range(frames):
            for taps in counts:
                engine.layouts.CLIPMAP_SPLAT_TAPS = taps  # shader_defines reads it at build
                prog.reload()
                _, img = frame(app)
                out[taps] = ([*out.get(taps, ([], img))[0], times[-1]], img)
    finally:
        engine.layouts.CLIPMAP_SPLAT_TAPS = default
        prog.reload()
    return out


def frame(app: App) -> tuple[float, np.ndarray]:
    """Place, upload and render one frame; wall time including the GPU finishing."""
    t = time.perf_counter()
    app.run_ticks(1)
    app.frame(0.0)
    img = app.runtime.read_output()[..., :3].astype(np.float64)  # read back = synchronised
    return time.perf_counter() - t, img


def main() -> None:
    """Print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=255)
    ap.add_argument("--levels", type=int, default=5)
    ap.add_argument("--size", default="320x180")
    ap.add_argument("--frames", type=int, default=7)
    ap.add_argument("--reference-frames", type=int, default=3)
    ap.add_argument("--worlds", default="1025,4097,16385",
                    help="world sides of the triangle count (1.)")
    ap.add_argument("--world", type=int, default=4097,
                    help="world side of the comparison with the full mesh (2.-4.), 2^k + 1")
    ap.add_argument("--fly-frames", type=int, default=120)
    args = parse_args(ap, smoke={"n": 31, "levels": 5, "size": "64x36", "frames": 1,
                                 "reference_frames": 1, "worlds": "257,513", "world": 513,
                                 "fly_frames": 2})
    size = tuple(int(v) for v in args.size.split("x"))
    gl = create_headless_context()
    cfg = ClipmapConfig(args.n, args.levels)
    print(f"renderer: {gl.info['GL_RENDERER']}; output {size[0]}x{size[1]}; clipmap n={cfg.n}, "
          f"L={cfg.levels}, view square {cfg.extent_cells()} cells of 1 m")

    print("\n1. triangles per frame (same view, camera over the world centre)")
    for world in (int(w) for w in args.worlds.split(",")):
        src = FunctionHeightSource(terrain, world, spacing=1.0, height_range=(-140.0, 140.0))
        centre = (world - 1) / 2
        app, clip = make_app(gl, src, cfg, size, (centre, 180.0, centre))
        frame(app)
        print(f"   world {world:>6}^2: {clip.stats.triangles:>9,} triangles, "
              f"{clip.stats.draws} draws ({clip.stats.culled} patches culled)")
        app.close()

    world = args.world
    z, x = np.mgrid[0:world, 0:world].astype(np.float32)
    t = time.perf_counter()
    src = ArrayHeightSource(terrain(x, z).astype(np.float32), spacing=1.0)
    del x, z
    print(f"\n   ({world:,}^2 world arrays built in {time.perf_counter() - t:.1f} s)")
    half = (world - 1) / 2
    pos = (half + 0.3, 180.0, half + 0.7)

    app, clip = make_app(gl, src, cfg, size, pos)
    frame(app)
    clip_pass = time_pass(app)
    times, img = [], None
    for _ in range(args.frames):
        dt, img = frame(app)
        times.append(dt)
    clip_ms, clip_tris = statistics.median(times) * 1e3, clip.stats.triangles
    clip_pass_ms = statistics.median(clip_pass) * 1e3
    clipmap_img = img

    # flying: 60 m/s along a curve, one frame per 1/60 s
    cam = esper.get_component(Camera)[0][1]
    uploaded, fly_times = [], []
    radius = 900 * (world - 1) / 4096  # the same curve, scaled to the world
    for i in range(args.fly_frames):
        a = i / 120 * 1.5
        cam.position = (pos[0] + radius * np.sin(a), 180.0, pos[2] - radius * (1 - np.cos(a)))
        dt, _ = frame(app)
        fly_times.append(dt)
        uploaded.append(clip.stats.bytes_uploaded)
    full_bytes = cfg.levels * cfg.texture_size ** 2 * BYTES_PER_TEXEL
    cam.position = pos
    taps = splat_taps(app, clip_pass, args.frames)
    app.close()

    ref_cfg = ClipmapConfig(world - 2, 1)
    ref, ref_clip = make_app(gl, src, ref_cfg, size, pos, culling=False)
    t = time.perf_counter()
    frame(ref)
    first = time.perf_counter() - t
    ref_pass = time_pass(ref)
    ref_times = []
    for _ in range(args.reference_frames):
        dt, ref_img = frame(ref)
        ref_times.append(dt)
    ref_ms, ref_tris = statistics.median(ref_times) * 1e3, ref_clip.stats.triangles
    ref_pass_ms = statistics.median(ref_pass) * 1e3
    ref.close()

    print(f"\n2. frame time, {world:,}^2 world, same view (medians; frame = whole frame incl. "
          "shadow, lighting, read-back; pass = the terrain G-buffer pass alone, fenced)")
    print(f"   clipmap:              frame {clip_ms:9.1f} ms  pass {clip_pass_ms:9.1f} ms  "
          f"{clip_tris:>11,} triangles")
    print(f"   full-resolution mesh: frame {ref_ms:9.1f} ms  pass {ref_pass_ms:9.1f} ms  "
          f"{ref_tris:>11,} triangles (first frame with upload {first:.1f} s)")
    print(f"   ratio full / clipmap: frame {ref_ms / clip_ms:9.1f} x   pass "
          f"{ref_pass_ms / clip_pass_ms:9.1f} x")
    mae = np.abs(clipmap_img - ref_img).mean()
    print(f"\n3. mean absolute pixel error clipmap vs full resolution: {mae:.2f} / 255 "
          f"(pixels off by > 16: {(np.abs(clipmap_img - ref_img).max(-1) > 16).mean():.1%})")
    print(f"\n4. uploads while flying at 60 m/s ({args.fly_frames} frames at 1/60 s)")
    print(f"   mean {statistics.mean(uploaded) / 1024:8.1f} KiB/frame, max "
          f"{max(uploaded) / 1024:8.1f} KiB; full re-upload of all levels "
          f"{full_bytes / 1024:8.1f} KiB/frame ({full_bytes / max(statistics.mean(uploaded), 1):.0f}x)")
    print(f"   frame time while flying: median {statistics.median(fly_times) * 1e3:.1f} ms")
    (every_t, every_img), (top_t, top_img) = (taps[k] for k in sorted(taps, reverse=True))
    every_ms, top_ms = statistics.median(every_t) * 1e3, statistics.median(top_t) * 1e3
    off = (np.abs(top_img - every_img).max(-1) > 1).mean()
    print(f"\n5. terrain pass by splat taps per pixel (median, fenced, {args.frames} frames each)")
    print(f"   every layer ({max(taps)}): {every_ms:8.1f} ms   the {min(taps)} of largest weight: "
          f"{top_ms:8.1f} ms   ratio {top_ms / every_ms:.2f}; pixels off by > 1: {off:.2%}")


if __name__ == "__main__":
    main()
