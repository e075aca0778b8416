"""`terra cameras`: the named viewpoints of the demo world (for `terra render --camera`)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from engine.errors import TerraError

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `cameras` subcommand."""
    from ._checks import seed

    p = sub.add_parser("cameras", help="list the named cameras of the demo world",
                       description="List the named viewpoints (spring, river, lake, overview) "
                                   "that `terra render --camera NAME` starts at.")
    p.add_argument("--seed", type=seed, default=0, help="world seed, 0..2**32-1 (default 0)")
    p.add_argument("--world", type=Path, default=None, metavar="FILE",
                   help="a world store (default: the generated demo world)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print one line per camera: name, position, yaw, pitch, what it shows."""
    from engine.world.store import WorldStore
    from game.scene import DEFAULT_CONFIG, store_water_and_cameras
    from game.world import demo_world_path

    if args.world is not None and not args.world.is_file():
        raise TerraError(f"--world {args.world}: no such world store")
    path = args.world or demo_world_path(int(DEFAULT_CONFIG["world_size"]), args.seed,
                                         float(DEFAULT_CONFIG["spacing"]),
                                         DEFAULT_CONFIG["world_cache"])
    with WorldStore.open(path, readonly=True) as store:
        _, cameras, _ = store_water_and_cameras(store)
    if cameras is None:
        raise TerraError(f"{path}: the world has no river and lake, so no named cameras")
    if args.json:
        print(json.dumps([p.to_dict() for p in cameras.poses.values()], indent=2))
        return 0
    for p in cameras.poses.values():
        x, y, z = p.position
        print(f"{p.name:9s} at ({x:7.1f}, {y:6.1f}, {z:7.1f})  yaw {p.yaw:+.2f}  "
              f"pitch {p.pitch:+.2f}  {p.help}")
    return 0
