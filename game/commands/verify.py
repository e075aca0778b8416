"""`terra verify FILE`: check a world store's header and every block, list the damaged ones.

A block is damaged when its checksum fails, it does not decode, or its values are absurd
(heights beyond 100 km, unknown material ids, normals not unit length). The header is damaged
when it no longer matches its checksum; a store written before header checksums is reported
as "header unchecked", not refused.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the `verify` subcommand."""
    p = sub.add_parser("verify", help="check a world store's blocks; exit 1 if any are damaged",
                       description="Check the header checksum of a world store (from "
                                   "`terra worldgen --out`), read and decode every block and "
                                   "check its values; list each damaged or missing block, or "
                                   "a tampered header, and exit 1 if there is one.")
    p.add_argument("file", type=Path, help="the world store")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Verify and report."""
    from engine.world.store import WorldStore

    from ._checks import input_file

    input_file(args.file, "world store")
    with WorldStore.open(args.file, readonly=True, check_header=False) as store:
        have, total = store.completeness()
        bad = store.verify()
        complete = store.complete
        header = store.header_state
    if header == "mismatch":
        print(f"damaged: header: seed, size or another header value was changed after "
              f"{args.file} was written (it does not match its checksum)")
    for _, why in bad:
        print(f"damaged: {why}")
    state = "complete" if complete else f"incomplete ({have} of {total} blocks written)"
    if bad or header == "mismatch":
        tampered = "; header tampered" if header == "mismatch" else ""
        print(f"terra verify: {args.file}: {len(bad)} of {total} blocks damaged{tampered}",
              file=sys.stderr)
        return 1
    checked = "ok" if header == "ok" else "unchecked (written before header checksums)"
    print(f"{args.file}: {have} blocks ok, store {state}, header {checked}")
    return 0
