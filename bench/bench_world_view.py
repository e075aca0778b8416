"""TerrainView figures: longest main-thread stall while the camera flies across 20 block
boundaries (target < 2 ms), and the memory a 9 x 9 ring holds.

Run: python bench/bench_world_view.py [--speed 3] [--k 9] [--smoke]
"""

from __future__ import annotations

import argparse
import gc
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
from _world_data import tile_source  # noqa: E402
from common import parse_args  # noqa: E402

from engine.world import BlockData, WorldStore  # noqa: E402
from engine.world.terrain_view import TerrainView  # noqa: E402

BS = 256


def build(path: Path, nb: int, rows: range) -> None:
    """A world nb x nb blocks; only the rows the flight sees are written (others read flat)."""
    fn, recipe, _ = tile_source(nb * BS)
    with WorldStore.create(path, nb * BS, BS) as s:
        for bz in rows:
            a = fn(recipe, 0, bz * BS, nb * BS, BS)
            s.write_blocks(
                BlockData(bx, bz, a.height[:, bx * BS : bx * BS + BS].copy(),
                          a.normal[:, bx * BS : bx * BS + BS].copy(),
                          a.material[:, bx * BS : bx * BS + BS].copy())
                for bx in range(nb)
            )


def main() -> None:
    """Fly the camera and time every `TerrainView.update` call."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--k", type=int, default=9)
    ap.add_argument("--threshold", type=int, default=1)
    ap.add_argument("--speed", type=float, default=3.0, help="blocks per second")
    ap.add_argument("--boundaries", type=int, default=20)
    ap.add_argument("--freeze-gc", action="store_true",
                    help="gc.freeze() after loading, as a game would after its loading screen")
    a = parse_args(ap, smoke={"k": 3, "boundaries": 2, "speed": 6.0})
    gc_ms: list[float] = []

    def on_gc(phase: str, info: dict) -> None:
        if threading.current_thread() is threading.main_thread():
            if phase == "start":
                on_gc.t = time.perf_counter()  # type: ignore[attr-defined]
            else:
                gc_ms.append((time.perf_counter() - on_gc.t) * 1e3)  # type: ignore[attr-defined]

    gc.callbacks.append(on_gc)
    r = a.k // 2
    nb = a.boundaries + 2 * r + 4
    cz = r + 2
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "fly.terra"
        t = time.perf_counter()
        build(path, nb, range(cz - r - 2, cz + r + 3))
        print(f"built {nb}x{nb} blocks world (rows {cz - r - 2}..{cz + r + 2}) in"
              f" {time.perf_counter() - t:.1f} s")
        store = WorldStore.open(path)
        view = TerrainView(store, k=a.k, threshold=a.threshold)
        x0 = (r + 1.5) * BS
        view.update((x0, 0, (cz + 0.5) * BS))
        t = time.perf_counter()
        view.wait_ready(120)
        print(f"initial {a.k}x{a.k} ring: {time.perf_counter() - t:.2f} s to load"
              f" ({view.disk_reads} reads)")
        if a.freeze_gc:
            gc.freeze()
        dt = 1 / 60
        frames = int(a.boundaries / a.speed / dt) + 1
        times, cpu, gc_frames, near_pending, recentres = [], [], [], 0, 0
        gc_ms.clear()
        start = time.perf_counter()
        for f in range(frames):
            pos = (x0 + a.speed * BS * f * dt, 0.0, (cz + 0.5) * BS)
            ngc = len(gc_ms)
            t, c = time.perf_counter(), time.thread_time()
            ch = view.update(pos)
            times.append(time.perf_counter() - t)
            cpu.append(time.thread_time() - c)
            if len(gc_ms) > ngc:
                gc_frames.append(f)
            recentres += ch.recentred
            cb = view.camera_block
            near_pending += any(view.block(cb[0] + i, cb[1] + j) is view.dummy
                                for i in (-1, 0, 1) for j in (-1, 0, 1))
            sleep = start + (f + 1) * dt - time.perf_counter()
            if sleep > 0:
                time.sleep(sleep)
        crossed = view.camera_block[0] - int(x0 // BS)
        ms = np.array(times) * 1e3
        print(f"flight: {frames} frames at 60 Hz, {a.speed} blocks/s, crossed {crossed} block"
              f" boundaries, {recentres} recentres, {view.disk_reads} disk reads")
        print(f"  main-thread update(): median {statistics.median(ms):.3f} ms,"
              f" p99 {np.percentile(ms, 99):.3f} ms, max {ms.max():.3f} ms (target < 2 ms)")
        no_gc = np.delete(ms, gc_frames)
        print(f"  max excluding the {len(gc_frames)} frames where the cyclic GC ran inside"
              f" update(): {no_gc.max():.3f} ms; longest GC pass {max(gc_ms, default=0):.3f} ms"
              f"{' (gc frozen)' if a.freeze_gc else ''}")
        c = np.array(cpu) * 1e3
        print(f"  its CPU time (excludes waiting for the GIL or a core): median"
              f" {statistics.median(c):.3f} ms, max {c.max():.3f} ms")
        print(f"  frames with a dummy block next to the camera: {near_pending}")
        print(f"  memory held by the {a.k}x{a.k} ring + spare LRU: {view.nbytes / 1e6:.1f} MB"
              f" ({a.k * a.k} x {BS}^2 x 17 B = {a.k * a.k * BS * BS * 17 / 1e6:.1f} MB ring)")
        for step in (1, 4, 16):
            x, z = view.camera_block[0] * BS - 127 * step, cz * BS - 127 * step
            t = time.perf_counter()
            for _ in range(10):
                view.sample_region(x, z, 255, 255, step)
            print(f"  sample_region 255x255 at step {step:2d}:"
                  f" {(time.perf_counter() - t) / 10 * 1e3:.2f} ms")
        view.close()
        store.close()


if __name__ == "__main__":
    main()
