"""What `terra profile --compare` flags on real runs: two runs of the same code, and the
shadow atlas at 1024 against 4096 texels.

    python bench/bench_profile_compare.py [--frames 80] [--size 256x144] [--resolution 4096]
        [--smoke]

Each comparison is one `bench/bench_frame.py --profile-out` run of this checkout against
itself (the two contenders alternate frame by frame, so both see the same load), then
`terra profile --compare`. Prints the rows it flags; for the resolution pair it splits them
into the passes that draw or sample the shadow atlas and the rest.

The default size is where a frame's passes do enough work to be measured. At 64x36 the
rest is not empty: the g-buffer pass, a few hundred microseconds there, runs after 64 MB
of 4096-texel atlas were written and finds its textures and buffers evicted from the CPU
caches, so it really does get slower (x1.16 to x1.33 mean in one run); at 256x144 its own
work dominates and nothing but the shadow rows is flagged.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

from common import parse_args

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from engine.profile_compare import SpanChange, compare_profiles  # noqa: E402
from engine.profiler import FENCE_WAITS, read_profile  # noqa: E402


def profiles(out: Path, frames: int, size: str, settings: list[str]) -> tuple[Path, Path]:
    """bench_frame's alternating runs: base at the defaults, new with `settings`."""
    cmd = [sys.executable, str(ROOT / "bench" / "bench_frame.py"), "--base", str(ROOT),
           "--frames", str(frames), "--warm", "2", "--size", size, "--profile-out", str(out),
           *[a for s in settings for a in ("--set", s)]]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=1800)
    if r.returncode != 0:
        raise SystemExit(f"bench_frame failed:\n{r.stderr[-3000:]}")
    return out / "base", out / "new"


def compared(base: Path, new: Path) -> list[SpanChange]:
    """`terra profile --compare`'s statistics of the two profile folders."""
    return compare_profiles(read_profile(base), read_profile(new))


def flagged(changes: list[SpanChange]) -> list[str]:
    """The rows marked slower or faster, as 'kind name verdict xMEAN (median xMEDIAN)' with
    the B/A ratios."""
    return [f"{c.key[0]} {c.key[1]} {c.verdict} x{c.ratio:.2f} (median x{c.median_ratio:.2f})"
            for c in changes if c.verdict in ("slower", "faster")]


def frame_ratio(changes: list[SpanChange]) -> str:
    """The whole frame's B/A ratios, flagged or not."""
    (c,) = [c for c in changes if c.key == ("frame", "frame")]
    return f"frame mean x{c.ratio:.2f}, median x{c.median_ratio:.2f}"


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--frames", type=int, default=80, help="timed frames per run")
    p.add_argument("--size", default="256x144", help="frame size")
    p.add_argument("--resolution", type=int, default=4096,
                   help="shadow.resolution of the second run (the first: 1024)")
    args = parse_args(p, smoke={"frames": 3, "resolution": 2048, "size": "64x36"})
    shadow = {"shadow", "shadow.clipmap", "shadow.terrain", "shadow.vegetation", "lighting"}
    with tempfile.TemporaryDirectory() as tmp:
        if not args.smoke:  # the smoke run takes the code path once, with the second pair
            same = flagged(compared(*profiles(Path(tmp) / "same", args.frames, args.size, [])))
            print(f"same code, {args.frames} frames each: {len(same)} rows flagged "
                  f"{same if same else ''}".rstrip())
        changes = compared(*profiles(Path(tmp) / "res", args.frames, args.size,  # base: 1024
                                     [f"shadow.resolution={args.resolution}"]))
        res, whole = flagged(changes), frame_ratio(changes)
    related = [r for r in res if r.split()[1] in shadow or r.split()[1] in ("frame", FENCE_WAITS)
               or r.startswith("gpu fence")]
    other = [r for r in res if r not in related]
    print(f"shadow.resolution 1024 vs {args.resolution} ({whole}): {len(related)} shadow "
          f"rows flagged {related}")
    print(f"  unrelated rows flagged: {len(other)} {other if other else ''}".rstrip())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
