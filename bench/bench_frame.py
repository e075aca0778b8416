"""Demo frame time on the headless context (llvmpipe) at 480x270, against another checkout.

    python bench/bench_frame.py [--base PATH] [--rounds 3] [--frames 12]

Each contender runs in its own process with its checkout first on `sys.path` (this one,
and `--base`, a checkout of an older commit). Rounds alternate A, B, A, B so a loaded
machine slows both alike; each round builds the demo (one tick per frame along the
flyover script), renders warm-up frames, then times `--frames` frames (frame + read-back,
which waits for the GPU). Prints every round's median, the medians over all frames and
the ratio B/A.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

WORKER = r"""
import json, sys, time
from engine.gpu.context import create_headless_context
from game.scene import build_app
frames, warm = int(sys.argv[1]), int(sys.argv[2])
settings = dict(a.split("=", 1) for a in sys.argv[3:])
gl = create_headless_context()
cfg = {"settings": settings} if settings else {}
app = build_app(0, cfg, gl, (480, 270), use_entry_points=False)
app.start()
times = []
for i in range(warm + frames):
    t = time.perf_counter()
    app.frame(app.clock.dt)
    app.runtime.read_output()
    if i >= warm:
        times.append((time.perf_counter() - t) * 1000.0)
app.close()
print("RESULT " + json.dumps(times))
"""


def run_one(root: Path, frames: int, warm: int, settings: list[str]) -> list[float]:
    """Frame times (ms) of one process running checkout `root`."""
    env = dict(os.environ, PYTHONPATH=str(root))
    out = subprocess.run([sys.executable, "-c", WORKER, str(frames), str(warm), *settings],
                         cwd=root, env=env, capture_output=True, text=True, check=True)
    line = [ln for ln in out.stdout.splitlines() if ln.startswith("RESULT ")][-1]
    return list(json.loads(line[7:]))


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--base", type=Path, default=None, help="checkout of the commit to compare with")
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--frames", type=int, default=12)
    p.add_argument("--warm", type=int, default=4)
    p.add_argument("--set", action="append", default=[], help="KEY=VALUE for this checkout")
    args = p.parse_args()
    contenders = [("new", ROOT, args.set)]
    if args.base is not None:
        contenders.insert(0, ("base", args.base.resolve(), []))
    allt: dict[str, list[float]] = {name: [] for name, _, _ in contenders}
    for r in range(args.rounds):
        for name, root, settings in contenders:
            t = run_one(root, args.frames, args.warm, settings)
            allt[name] += t
            print(f"round {r + 1} {name}: median {statistics.median(t):.1f} ms "
                  f"(min {min(t):.1f}, max {max(t):.1f}, {len(t)} frames)", flush=True)
    med = {name: statistics.median(t) for name, t in allt.items()}
    for name, m in med.items():
        print(f"{name}: median {m:.1f} ms per frame over {len(allt[name])} frames")
    if "base" in med:
        print(f"ratio new/base (medians): {med['new'] / med['base']:.3f}")
        mean = {name: statistics.fmean(t) for name, t in allt.items()}
        print(f"means: base {mean['base']:.1f} ms, new {mean['new']:.1f} ms, ratio "
              f"{mean['new'] / mean['base']:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
