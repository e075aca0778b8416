"""`terra sph`: SPH water benchmarks and validation scenes."""

from __future__ import annotations

import argparse
import json

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add `sph bench` and `sph scene`."""
    p = sub.add_parser("sph", help="SPH water: benchmark and validation scenes",
                       description="Run the OpenCL SPH water solver.")
    sph = p.add_subparsers(dest="sph_command", metavar="SPH_COMMAND")
    b = sph.add_parser("bench", help="particle-steps per second of a breaking block")
    b.add_argument("--particles", type=int, default=65536, help="particle count (default 65536)")
    b.add_argument("--grid", choices=("atomic", "sorted"), default="sorted")
    b.add_argument("--substeps", type=int, default=5, help="substeps per timed batch")
    b.add_argument("--json", action="store_true", help="print one JSON object")
    b.set_defaults(func=run_bench)
    s = sph.add_parser("scene", help="run a validation scene: hydrostatic, dambreak, basin")
    s.add_argument("name", help="hydrostatic | dambreak | basin")
    s.add_argument("--steps", type=int, default=None,
                   help="engine ticks of 1/60 s (default: the scene's own length)")
    s.add_argument("--grid", choices=("atomic", "sorted"), default="sorted")
    s.add_argument("--json", action="store_true", help="print the measurements as JSON")
    s.add_argument("--video", metavar="FILE.mp4", help="also write a headless side-view video")
    s.set_defaults(func=run_scene_cmd)
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])


def run_bench(args: argparse.Namespace) -> int:
    """Measure and print throughput."""
    from engine.errors import TerraError
    from engine.gpu.cl import create_cl_context
    from engine.sph.bench import measure

    if args.particles < 1 or args.substeps < 1:
        raise TerraError("--particles and --substeps must be positive")
    r = measure(create_cl_context(), args.particles, args.grid, args.substeps)
    if args.json:
        print(json.dumps({k: r[k] for k in ("particles", "grid", "device",
                                            "particle_steps_per_s")}))
    else:
        print(f"{r['particles']} particles, {r['grid']} grid on {r['device']}: "
              f"{r['particle_steps_per_s']:.3g} particle-steps/s ({r['substep_ms']:.2f} ms/substep)")
    return 0


def run_scene_cmd(args: argparse.Namespace) -> int:
    """Run a scene, print its measurements, optionally write a video."""
    from engine.errors import TerraError
    from engine.gpu.cl import create_cl_context
    from engine.sph.runs import dambreak_error, run_scene
    from engine.sph.scenes import SCENES, make_scene

    if args.name not in SCENES:
        raise TerraError(f"unknown scene '{args.name}', expected one of {', '.join(SCENES)}")
    if args.steps is not None and args.steps < 1:
        raise TerraError("--steps must be at least 1")
    writer, frame = None, None
    if args.video:
        writer, frame = _video(args.video, make_scene(args.name).domain)
    try:
        r = run_scene(create_cl_context(), args.name, args.steps, args.grid, frame=frame)
    finally:
        if writer is not None:
            writer.close()
    if args.name == "dambreak":
        r["martin_moyce"] = dambreak_error(r)
    if args.json:
        if args.name == "dambreak":  # exactly the series; the comparison is in the text form
            print(json.dumps({k: r[k] for k in ("L", "H", "g", "t", "front")}))
        else:
            print(json.dumps(r))
    else:
        for k, v in r.items():
            if k not in ("t", "front"):
                print(f"{k:16s} {v}")
    return 0


def _video(path: str, box):  # type: ignore[no-untyped-def]
    """An imageio writer and a per-tick callback that adds one frame."""
    from engine.errors import TerraError
    from engine.sph.video import splat_side_view

    try:
        import imageio.v2 as imageio
    except ImportError as exc:
        raise TerraError("--video needs imageio and imageio-ffmpeg (pip install terra[video])") from exc
    try:
        writer = imageio.get_writer(path, fps=60, codec="libx264", quality=7, macro_block_size=2)
    except Exception as exc:  # imageio reports a missing ffmpeg or a bad path this way
        raise TerraError(f"cannot write video {path}: {exc}") from exc

    def frame(solver, tick):  # type: ignore[no-untyped-def]
        pos, vel = solver.read()
        writer.append_data(splat_side_view(pos, vel, box))

    return writer, frame
