"""Seeking in a replay: the time to reach the last tick of a recording with SPH water from
its last snapshot against replaying it from the first tick, and the size of one snapshot.

Records `--ticks` ticks of the flyover over a small demo world (257 samples a side) with
the river's SPH water on, a snapshot every `--snapshot-every` ticks, then times
`seek(..., last tick)` and a replay of every tick (both build and start the app the same
way, its time is printed apart) and checks that both end in the recorded state hashes.

    python bench/bench_replay_seek.py [--ticks 6000] [--snapshot-every 600]
        [--particles 2048] [--smoke]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from common import parse_args

from engine.input import ScriptedInput
from engine.replay import Recording, record, snapshot_path
from engine.replay_seek import SnapshotFile, seek
from game.input_scripts import flyover
from game.scene import DEFAULT_CONFIG, build_app


def _config(particles: int, solver: str) -> dict[str, object]:
    return {"input_script": "flyover", "stream_sync": True, "river_water": True,
            "settings": {"sph.enabled": "true", "sph.particles": str(particles),
                         "sph.solver": solver}}


def main() -> None:
    """Record, then print the seek and full-replay times and the snapshot sizes."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ticks", type=int, default=6000, help="ticks recorded")
    ap.add_argument("--snapshot-every", type=int, default=600, help="ticks between snapshots")
    ap.add_argument("--particles", type=int, default=2048, help="SPH particle slots")
    ap.add_argument("--solver", default="wcsph", choices=("wcsph", "dfsph"))
    ap.add_argument("--keep", type=Path, default=None, help="also save the recording here")
    args = parse_args(ap, smoke={"ticks": 60, "snapshot_every": 20, "particles": 256})
    DEFAULT_CONFIG.update(world_size=257, clipmap_n=31, clipmap_levels=2)

    def make(rec: Recording):  # type: ignore[no-untyped-def]
        return build_app(rec.seed, rec.config, gl=None, script=None, use_entry_points=False)

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.replay"
        app = build_app(7, _config(args.particles, args.solver), gl=None, script=None,
                        use_entry_points=False)
        t0 = time.perf_counter()
        try:
            rec = record(app, ScriptedInput(flyover), args.ticks, 1, args.snapshot_every)
        finally:
            app.close()
        recording_s = time.perf_counter() - t0
        rec.save(path)
        if args.keep is not None:
            rec.save(args.keep)
        rec = Recording.load(path)
        last = rec.ticks - 1
        sizes = [r.length for r in rec.snapshots.values()]

        t0 = time.perf_counter()
        app = make(rec)
        app.run_ticks(0)
        startup_s = time.perf_counter() - t0
        app.close()

        t0 = time.perf_counter()
        full = seek(rec, make, last, None)
        full_s = time.perf_counter() - t0
        full_hashes = full.app.state_hashes()
        full.app.close()

        t0 = time.perf_counter()
        sought = seek(rec, make, last, SnapshotFile(rec, snapshot_path(path)))
        seek_s = time.perf_counter() - t0
        seek_hashes = sought.app.state_hashes()
        sought.app.close()

    same = full_hashes == seek_hashes == rec.hashes[last]
    print(f"recording: {rec.ticks} ticks, {args.particles} SPH particles ({args.solver}), "
          f"recorded in {recording_s:.2f} s")
    print(f"snapshots: {len(sizes)}, {sum(sizes) / max(1, len(sizes)) / 1024:.1f} KiB each "
          f"on average (largest {max(sizes, default=0) / 1024:.1f} KiB)")
    print(f"app build and start (in both times below): {startup_s:.2f} s")
    print(f"replay from the first tick to tick {last}: {full_s:.2f} s ({full.ran} ticks)")
    print(f"seek to tick {last} from the snapshot of tick {sought.start}: {seek_s:.2f} s "
          f"({sought.ran} ticks), {full_s / max(seek_s, 1e-9):.1f}x faster")
    print(f"state hashes at tick {last}: seek, replay and recording "
          f"{'agree' if same else 'DIFFER'}")
    for name, result in (("replay", full), ("seek", sought)):
        if result.divergence is not None:
            print(f"{name}: {result.divergence}")
    if not same or full.divergence or sought.divergence:
        raise SystemExit(1)


if __name__ == "__main__":
    main()
