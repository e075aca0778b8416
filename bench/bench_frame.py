"""Demo frame time on the headless context (llvmpipe) at 480x270, against another checkout.

    python bench/bench_frame.py [--base PATH] [--frames 60] [--warm 4] [--set KEY=VALUE]
        [--size 480x270] [--profile-out DIR] [--smoke]

Each contender runs in its own process with its checkout first on `sys.path` (this one,
and `--base`, a checkout of an older commit), builds the demo (one tick per frame along
the flyover script) and renders `--warm` frames. Then both processes stay alive and
frames alternate A, B, A, B, one at a time, so a loaded machine slows both alike; each
frame is timed in its process (frame + read-back, which waits for the GPU). Prints the
medians and means over all frames, the ratio B/A of each, and the median of the ratios of
neighbouring pairs. `--smoke` compares this checkout with itself, a few frames at 64x36.

`--profile-out DIR` profiles the timed frames too (every system and pass, CPU and GPU, as
`terra profile` does; its fences slow the frame a little) and writes each contender's
profile folder, `DIR/base` and `DIR/new`: `terra profile --compare DIR/base DIR/new` then
compares two runs made under the same load.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
from pathlib import Path

from common import parse_args

ROOT = Path(__file__).resolve().parents[1]

WORKER = r"""
import sys, time
from pathlib import Path
from engine.gpu.context import create_headless_context
from game.scene import build_app
warm, size = int(sys.argv[1]), tuple(int(v) for v in sys.argv[2].split("x"))
profile_out = sys.argv[3]
settings = dict(a.split("=", 1) for a in sys.argv[4:])
gl = create_headless_context()
cfg = {"settings": settings} if settings else {}
app = build_app(0, cfg, gl, size, profile=bool(profile_out), use_entry_points=False)
app.start()
if profile_out:
    from engine.gpu.timers import PassTimer
    app.pass_timer = PassTimer(app.gl, app.profiler)
def frame():
    t = time.perf_counter()
    app.frame(app.clock.dt)
    app.runtime.read_output()
    return (time.perf_counter() - t) * 1000.0
app.profiler.enabled = False  # the timed frames only
for _ in range(warm):
    frame()
app.profiler.enabled = bool(profile_out)
print("READY", flush=True)
for line in sys.stdin:
    if line.strip() != "frame":
        break
    print(f"MS {frame()}", flush=True)
if profile_out:
    app.profiler.write(Path(profile_out))
app.close()
"""


class Worker:
    """One contender's process: a demo app that renders one frame per request."""

    def __init__(self, root: Path, warm: int, size: str, settings: list[str],
                 profile_out: Path | None = None) -> None:
        env = dict(os.environ, PYTHONPATH=str(root))
        self.proc = subprocess.Popen([sys.executable, "-c", WORKER, str(warm), size,
                                      str(profile_out or ""), *settings],
                                     cwd=root, env=env, stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True)

    def ready(self) -> None:
        """Wait until the demo is built and warm."""
        self._expect("READY")

    def _expect(self, prefix: str) -> str:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            if line.startswith(prefix):
                return line[len(prefix):].strip()
        raise RuntimeError(f"worker ended before {prefix!r} (exit {self.proc.wait()})")

    def frame(self) -> float:
        """Render one frame; its time in ms."""
        assert self.proc.stdin is not None
        self.proc.stdin.write("frame\n")
        self.proc.stdin.flush()
        return float(self._expect("MS "))

    def close(self) -> None:
        """End the worker (it writes its profile first); fail if it did not end cleanly."""
        assert self.proc.stdin is not None
        self.proc.stdin.close()
        if self.proc.wait() != 0:
            raise RuntimeError(f"worker failed (exit {self.proc.returncode})")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--base", type=Path, default=None, help="checkout of the commit to compare with")
    p.add_argument("--frames", type=int, default=60, help="timed frames per contender")
    p.add_argument("--warm", type=int, default=4)
    p.add_argument("--set", action="append", default=[], help="KEY=VALUE for this checkout")
    p.add_argument("--size", default="480x270", help="output WxH")
    p.add_argument("--profile-out", type=Path, default=None,
                   help="write each contender's profile folder (DIR/base, DIR/new) of the "
                        "timed frames, for terra profile --compare")
    args = parse_args(p, smoke={"base": ROOT, "frames": 2, "warm": 1, "size": "64x36"})
    contenders = [("new", ROOT, args.set)]
    if args.base is not None:
        contenders.insert(0, ("base", args.base.resolve(), []))
    out = args.profile_out.resolve() if args.profile_out is not None else None
    workers = {name: Worker(root, args.warm, args.size, settings,
                            out / name if out is not None else None)
               for name, root, settings in contenders}
    for w in workers.values():  # both build at once; the timed frames alternate
        w.ready()
    allt: dict[str, list[float]] = {name: [] for name in workers}
    try:
        for i in range(args.frames):
            for name, w in workers.items():
                allt[name].append(w.frame())
            if (i + 1) % 10 == 0:
                print(f"{i + 1} frames: " + ", ".join(
                    f"{n} {statistics.median(t):.1f} ms" for n, t in allt.items()), flush=True)
    finally:
        for w in workers.values():
            w.close()
    med = {name: statistics.median(t) for name, t in allt.items()}
    mean = {name: statistics.fmean(t) for name, t in allt.items()}
    for name in allt:
        print(f"{name}: median {med[name]:.1f} ms, mean {mean[name]:.1f} ms, "
              f"min {min(allt[name]):.1f}, max {max(allt[name]):.1f} over {len(allt[name])} frames")
    if out is not None:
        print(f"profiles: {', '.join(str(out / name) for name in allt)}")
    if "base" in med:
        pairs = [n / b for n, b in zip(allt["new"], allt["base"], strict=True)]
        print(f"ratio new/base: medians {med['new'] / med['base']:.3f}, means "
              f"{mean['new'] / mean['base']:.3f}, median of paired ratios "
              f"{statistics.median(pairs):.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
