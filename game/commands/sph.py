"""`terra sph`: SPH water benchmarks and validation scenes."""

from __future__ import annotations

import argparse
import json
import math

__all__ = ["register"]

_SOLVER_HELP = "pressure solver: wcsph (Müller 2003) or dfsph (Bender & Koschier 2015)"


def register(sub: argparse._SubParsersAction) -> None:
    """Add `sph bench` and `sph scene`."""
    p = sub.add_parser("sph", help="SPH water: benchmark and validation scenes",
                       description="Run the OpenCL SPH water solver.")
    sph = p.add_subparsers(dest="sph_command", metavar="SPH_COMMAND")
    b = sph.add_parser("bench", help="throughput of a breaking block or the demo's water")
    b.add_argument("--particles", default="65536", help="particle count (default 65536)")
    b.add_argument("--grid", choices=("atomic", "sorted"), default="sorted")
    b.add_argument("--solver", default=None, help=_SOLVER_HELP + " (default wcsph; demo: its own)")
    b.add_argument("--substeps", default="5", help="substeps per timed batch (block)")
    b.add_argument("--scene", default="block",
                   help="block: a breaking block of --particles; demo: the demo river's water "
                        "configuration (its particle count, spacing and solver)")
    b.add_argument("--json", action="store_true", help="print one JSON object")
    b.set_defaults(func=run_bench)
    s = sph.add_parser("scene", help="run a validation scene: hydrostatic, dambreak, basin")
    s.add_argument("name", help="hydrostatic | dambreak | basin")
    s.add_argument("--steps", default=None,
                   help="engine ticks of 1/60 s (default: the scene's own length)")
    s.add_argument("--grid", choices=("atomic", "sorted"), default="sorted")
    s.add_argument("--solver", default="wcsph", help=_SOLVER_HELP + " (default wcsph)")
    s.add_argument("--json", action="store_true", help="print the measurements as JSON")
    s.add_argument("--video", metavar="FILE.mp4", help="also write a headless side-view video")
    s.set_defaults(func=run_scene_cmd)
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])


def _count(text: str | None, name: str, default: int | None = None) -> int | None:
    """A positive whole number from the command line, or a TerraError naming the option."""
    from engine.errors import TerraError

    if text is None:
        return default
    try:
        value = float(text)
    except ValueError:
        raise TerraError(f"{name} must be a positive whole number, got {text!r}") from None
    if not math.isfinite(value) or value < 1 or value != int(value):
        raise TerraError(f"{name} must be a positive whole number, got {text!r}")
    return int(value)


def _solver(text: str | None, grid: str) -> str | None:
    from engine.errors import TerraError
    from engine.sph.params import SOLVERS

    if text is None:
        return None
    if text not in SOLVERS:
        raise TerraError(f"unknown solver {text!r}, expected one of {', '.join(SOLVERS)}")
    if text == "dfsph" and grid != "sorted":
        raise TerraError("--solver dfsph runs on the sorted grid only")
    return text


def run_bench(args: argparse.Namespace) -> int:
    """Measure and print throughput."""
    from engine.errors import TerraError
    from engine.gpu.cl import create_cl_context
    from engine.sph.bench import measure, measure_demo

    solver = _solver(args.solver, args.grid)
    if args.scene not in ("block", "demo"):
        raise TerraError(f"unknown bench scene {args.scene!r}, expected block or demo")
    particles = _count(args.particles, "--particles")
    substeps = _count(args.substeps, "--substeps")
    assert particles is not None and substeps is not None
    if args.scene == "demo":
        r = measure_demo(create_cl_context(), solver, args.grid)
    else:
        r = measure(create_cl_context(), particles, args.grid, substeps, solver=solver or "wcsph")
    keys = ("particles", "grid", "solver", "device", "particle_steps_per_s", "dt",
            "sim_seconds_per_s")
    if args.json:
        print(json.dumps({k: r[k] for k in keys + (("scene",) if args.scene == "demo" else ())}))
    else:
        print(f"{r['particles']} particles, {r['solver']} on the {r['grid']} grid, {r['device']}: "
              f"{r['particle_steps_per_s']:.3g} particle-steps/s ({r['substep_ms']:.2f} ms/substep), "
              f"dt {r['dt'] * 1e3:.3g} ms, {r['sim_seconds_per_s']:.3g} simulated s per s")
    return 0


def run_scene_cmd(args: argparse.Namespace) -> int:
    """Run a scene, print its measurements, optionally write a video."""
    from engine.errors import TerraError
    from engine.gpu.cl import create_cl_context
    from engine.sph.runs import dambreak_error, run_scene
    from engine.sph.scenes import SCENES, make_scene

    if args.name not in SCENES:
        raise TerraError(f"unknown scene '{args.name}', expected one of {', '.join(SCENES)}")
    steps = _count(args.steps, "--steps")
    solver = _solver(args.solver, args.grid)
    writer, frame = None, None
    if args.video:
        writer, frame = _video(args.video, make_scene(args.name).domain)
    try:
        r = run_scene(create_cl_context(), args.name, steps, args.grid, frame=frame,
                      solver=solver)
    finally:
        if writer is not None:
            writer.close()
    if args.name == "dambreak":
        r["martin_moyce"] = dambreak_error(r)
    if args.json:
        if args.name == "dambreak":  # the series; the comparison is in the text form
            print(json.dumps({k: r[k] for k in ("L", "H", "g", "t", "front", "solver", "dt",
                                                "sim_seconds_per_s")}))
        else:
            print(json.dumps(r))
    else:
        for k, v in r.items():
            if k not in ("t", "front"):
                print(f"{k:20s} {v}")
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
