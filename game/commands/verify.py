"""`terra verify FILE`: check every block of a world store and list the damaged ones."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `verify` subcommand."""
    p = sub.add_parser("verify", help="check a world store's blocks; exit 1 if any are damaged",
                       description="Read and decode every block of a world store (from "
                                   "`terra worldgen --out`); list each damaged or missing "
                                   "block and exit 1 if there is one.")
    p.add_argument("file", type=Path, help="the world store")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Verify and report."""
    from engine.world.store import WorldStore

    from ._checks import input_file

    input_file(args.file, "world store")
    with WorldStore.open(args.file, readonly=True) as store:
        have, total = store.completeness()
        bad = store.verify()
        complete = store.complete
    for _, why in bad:
        print(f"damaged: {why}")
    state = "complete" if complete else f"incomplete ({have} of {total} blocks written)"
    if bad:
        print(f"terra verify: {args.file}: {len(bad)} of {total} blocks damaged", file=sys.stderr)
        return 1
    print(f"{args.file}: {have} blocks ok, store {state}")
    return 0
