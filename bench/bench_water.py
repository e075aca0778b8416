"""Cost of the water passes and the real-time factor of the demo's river water.

1. Screen-space fluid: a block of particles filling most of a 480x270 view, rendered with
   the fluid passes on and off in alternation (two apps on one GL context); the cost is the
   median frame time with water minus the median without, per particle count and filter.
2. The demo river (`terra render --camera river`): the SPH reach's solver on this machine's
   OpenCL device, ticks timed in batches of one simulated second; the real-time factor is
   simulated seconds per wall-clock second (median of the batches).

Run: python bench/bench_water.py [--counts 8192,32768,131072] [--frames 9] [--sph-batches 5]
    [--size 480x270] [--batch-seconds 1] [--smoke]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time

import esper
import numpy as np
from common import parse_args

from engine.app import App
from engine.components import Camera, Sun
from game.scene import core
from systems.water import FILTER_MODES


def block(n: int, rng: np.random.Generator) -> np.ndarray:
    """n particles 0.5 m apart in a block 40 m wide, in front of the camera, as float4."""
    side = int(np.ceil((n / 4) ** 0.5))
    g = np.arange(side) * 0.5 - side * 0.25
    x, z = np.meshgrid(g, g)
    layers = [np.stack([x.ravel(), np.full(x.size, -0.5 * k), z.ravel() - 30.0], -1)
              for k in range(4)]
    p = np.concatenate(layers)[:n] + rng.normal(0.0, 0.05, (n, 3))
    out = np.zeros((n, 4), np.float32)
    out[:, :3] = p
    return out


def make_app(gl, particles: np.ndarray, settings: dict[str, object],
             size: tuple[int, int] = (480, 270)) -> App:
    def scene(app):
        core(app)

        for k, v in settings.items():
            app.settings.set(k, v)
        app.graph.import_buffer("sph.particles", gl.buffer(particles.tobytes()))
        esper.create_entity(Camera(position=(0.0, 12.0, 0.0), yaw=0.0, pitch=-0.45,
                                   near=0.1, far=500.0))
        esper.create_entity(Sun(time_of_day=0.3, day_length_s=0.0))

    app = App(gl=gl, output_size=size)
    app.use(scene)
    app.start()
    return app


def frame_ms(app: App, gl) -> float:
    app.activate()
    gl.finish()
    t = time.perf_counter()
    app.frame(1 / 60)
    gl.finish()
    return (time.perf_counter() - t) * 1e3


def bench_passes(counts: list[int], frames: int,
                 size: tuple[int, int] = (480, 270)) -> list[dict[str, object]]:
    from engine.gpu.context import create_headless_context

    gl = create_headless_context()
    rng = np.random.default_rng(0)
    rows = []
    for n in counts:
        pts = block(n, rng)
        for filt in FILTER_MODES:
            on = make_app(gl, pts, {"water.filter": filt}, size)
            off = make_app(gl, pts, {"water.enabled": False}, size)
            try:
                for a in (on, off):
                    frame_ms(a, gl)  # warm: programs, first upload
                t_on, t_off = [], []
                for _ in range(frames):  # alternate the contenders
                    t_on.append(frame_ms(on, gl))
                    t_off.append(frame_ms(off, gl))
            finally:
                on.close()
                off.close()
            row = {"particles": n, "filter": filt, "frame_ms_with": statistics.median(t_on),
                   "frame_ms_without": statistics.median(t_off)}
            row["water_ms"] = row["frame_ms_with"] - row["frame_ms_without"]
            rows.append(row)
            print(f"{n:>7} particles  {filt:>12}  water passes {row['water_ms']:7.1f} ms "
                  f"(frame {row['frame_ms_with']:.1f} vs {row['frame_ms_without']:.1f} ms)",
                  flush=True)
    return rows


def bench_river(batches: int, solver: str = "wcsph", batch_s: float = 1.0) -> dict[str, object]:
    from game.scene import build_app
    from systems.sph import FluidState

    app = build_app(0, {"camera": "river", "settings": {"sph.solver": solver}}, gl=None,
                    script="idle", use_entry_points=False)
    try:
        t = time.perf_counter()
        app.start()  # builds the solver and runs its warm-up
        startup = time.perf_counter() - t
        app.activate()
        fluid_state = esper.get_component(FluidState)[0][1]
        solver = fluid_state.solver
        ticks = max(1, int(round(batch_s / app.clock.dt)))
        walls = []
        steps0 = solver.stats.steps
        for _ in range(batches):
            t = time.perf_counter()
            solver.run(ticks)
            solver.dev.queue.finish()
            walls.append(time.perf_counter() - t)
        substeps = (solver.stats.steps - steps0) / (batches * ticks)
        pos, _ = solver.read()
        wall = statistics.median(walls) / (ticks * app.clock.dt)  # per simulated second
        out = {"solver": fluid_state.params.solver, "device": solver.dev.name, "particles": int(solver.n),
               "alive": int((pos[:, 3] >= 0).sum()), "dx": fluid_state.params.dx,
               "substeps_per_tick": substeps,
               "startup_with_warmup_s": startup, "warmup_sim_s": fluid_state.warmup,
               "wall_per_sim_s": wall, "real_time_factor": 1.0 / wall}
    finally:
        app.close()
    print(f"river water ({out['solver']}): {out['particles']} slots ({out['alive']} alive), "
          f"dx {out['dx']} m, {out['substeps_per_tick']:.1f} substeps per tick on {out['device']}: "
          f"{out['wall_per_sim_s'] * 1e3:.0f} ms per simulated second, real-time factor "
          f"{out['real_time_factor']:.2f} (start-up with {out['warmup_sim_s']} s warm-up "
          f"{out['startup_with_warmup_s']:.1f} s)", flush=True)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--counts", default="8192,32768,131072")
    ap.add_argument("--frames", type=int, default=9)
    ap.add_argument("--sph-batches", type=int, default=5)
    ap.add_argument("--skip-passes", action="store_true")
    ap.add_argument("--solvers", default="wcsph,dfsph")
    ap.add_argument("--size", default="480x270", help="output WxH of the pass timings")
    ap.add_argument("--batch-seconds", type=float, default=1.0,
                    help="simulated seconds per timed batch of the river")
    args = parse_args(ap, smoke={"counts": "512", "frames": 1, "sph_batches": 1, "size": "64x36",
                                 "batch_seconds": 0.05})
    size = tuple(int(v) for v in args.size.split("x"))
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"load average {load:.2f}")
    rows = [] if args.skip_passes else bench_passes([int(c) for c in args.counts.split(",")],
                                                    args.frames, size)  # type: ignore[arg-type]
    river = [bench_river(args.sph_batches, s, args.batch_seconds) for s in args.solvers.split(",")]
    print(json.dumps({"passes": rows, "river": river}))


if __name__ == "__main__":
    main()
