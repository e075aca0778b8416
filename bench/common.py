"""What the benchmarks share: the `--smoke` switch and optional peer libraries.

A smoke run (`python bench/bench_x.py --smoke`) takes the same code paths as the full run
at tiny sizes and one repetition, and prints its figures the same way: it shows that the
bench still runs, in seconds; its figures say nothing about speed.
"""

from __future__ import annotations

import argparse
import importlib
from collections.abc import Sequence
from types import ModuleType
from typing import Any

__all__ = ["parse_args", "peer", "BENCH_EXTRA"]

BENCH_EXTRA = "pip install 'terra[bench]' (or make bench)"


def parse_args(parser: argparse.ArgumentParser, smoke: dict[str, Any],
               argv: Sequence[str] | None = None) -> argparse.Namespace:
    """Add `--smoke` to `parser` and parse `argv` (default: the command line).

    With `--smoke`, the arguments named in `smoke` default to the values given there
    (tiny sizes, one repetition); an argument given on the command line still wins.
    """
    dests = {a.dest for a in parser._actions}
    unknown = sorted(set(smoke) - dests)
    if unknown:  # a renamed argument would otherwise leave the smoke run at full size
        raise ValueError(f"smoke values for arguments the parser lacks: {', '.join(unknown)}")
    parser.add_argument("--smoke", action="store_true",
                        help="tiny sizes and one repetition, to check that the bench runs")
    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument("--smoke", action="store_true")
    if pre.parse_known_args(argv)[0].smoke:
        parser.set_defaults(**smoke)
    args = parser.parse_args(argv)
    if args.smoke:
        print(f"smoke run of {parser.prog}: tiny sizes, one repetition (figures not comparable)",
              flush=True)
    return args


def peer(name: str) -> ModuleType | None:
    """Import an optional peer library a bench compares against, or say why it is skipped."""
    try:
        return importlib.import_module(name)
    except ImportError:
        print(f"{name}: skipped, not installed (a peer from the bench extra: {BENCH_EXTRA})",
              flush=True)
        return None
