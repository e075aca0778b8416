"""Engine overhead: schedule per frame (20 empty systems, 1,000 entities) and graph execution
(20 passes). Prints medians of Python time per frame; targets: < 1 ms and < 0.5 ms.

    python bench/bench_engine.py [--frames 2000] [--smoke]
"""

from __future__ import annotations

import argparse
import statistics
import time
from dataclasses import dataclass

import esper
from common import parse_args

from engine.app import App
from engine.gpu.resources import Stage, Target
from engine.schedule import Phase, System


@dataclass(slots=True)
class Position:
    x: float = 0.0
    y: float = 0.0


def empty_system(i: int) -> System:
    cls = type(f"Empty{i}", (System,), {"name": f"empty{i}", "phase": Phase.SIM,
                                        "after": (f"empty{i - 1}",) if i else ()})
    return cls()


def bench_schedule(frames: int = 2000) -> float:
    app = App()
    for i in range(20):
        app.add_system(empty_system(i))
    for i in range(1000):
        esper.create_entity(Position(float(i), 0.0))
    app.start()
    times = []
    for _ in range(frames):
        t = time.perf_counter_ns()
        app.frame(app.clock.dt)
        times.append(time.perf_counter_ns() - t)
    app.close()
    return statistics.median(times) / 1e6


def bench_graph(frames: int = 2000, compiles: int = 20) -> tuple[float, float]:
    from engine.gpu.context import create_headless_context

    gl = create_headless_context()
    app = App(gl=gl, output_size=(64, 64))
    prev = None
    for i in range(20):
        name = "ldr" if i == 19 else f"t{i}"
        app.graph.add_pass(f"pass{i}", lambda ctx: None, stage=Stage.HDR_POST,
                           reads=(prev,) if prev else (), writes=(Target(name, "rgba8", clear=None),))
        prev = name
    app.start()
    times = []
    for _ in range(frames):
        t = time.perf_counter_ns()
        app.runtime.execute()
        times.append(time.perf_counter_ns() - t)
    t = time.perf_counter_ns()
    for _ in range(compiles):
        app.graph.compile((64, 64), 16)
    compile_ms = (time.perf_counter_ns() - t) / compiles / 1e6
    app.close()
    return statistics.median(times) / 1e6, compile_ms


def main() -> None:
    """Print the three figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=2000, help="timed frames of each")
    ap.add_argument("--compiles", type=int, default=20, help="timed compiles of the graph")
    args = parse_args(ap, smoke={"frames": 20, "compiles": 1})
    sched = bench_schedule(args.frames)
    graph, compile_ms = bench_graph(args.frames, args.compiles)
    print(f"schedule: 20 empty systems, 1000 entities: {sched:.4f} ms per frame (median; target < 1 ms)")
    print(f"frame graph: 20 passes executed: {graph:.4f} ms per frame (median; target < 0.5 ms)")
    print(f"frame graph: compile of 20 passes: {compile_ms:.3f} ms (once, and on resize)")


if __name__ == "__main__":
    main()
