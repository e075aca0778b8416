"""GPU time per pass: timer queries where the driver answers, fenced CPU time otherwise.

Mesa llvmpipe answers GL_TIME_ELAPSED queries with garbage (0 or 0xFFFFFFFF),
so `detect_timer_mode` runs one probe query around real work and checks the
answer is plausible; if not, profiling falls back to `ctx.finish()` fences
around each pass and measures CPU wall time between them.
"""

from __future__ import annotations

import time
from typing import Any

import moderngl

from engine.gpu.context import SOFTWARE_RENDERERS
from engine.profiler import Profiler

__all__ = ["detect_timer_mode", "choose_timer_mode", "PassTimer", "SOFTWARE_RENDERERS"]

_GARBAGE = {0, 0xFFFFFFFF, 0xFFFFFFFFFFFFFFFF}


def detect_timer_mode(gl: moderngl.Context, repeats: int = 3) -> str:
    """Return 'timer-query' when GL time queries give plausible numbers, else 'fenced-cpu'.

    A software renderer always gets 'fenced-cpu'. Otherwise `repeats` probes of real work
    are timed both ways and `choose_timer_mode` judges them.
    """
    renderer = str(gl.info.get("GL_RENDERER", "")).lower()
    # a CPU rasterizer's time queries measure nothing useful, and on a loaded machine its
    # answers can look plausible by chance: decided by name
    if any(name in renderer for name in SOFTWARE_RENDERERS):
        return "fenced-cpu"
    try:
        tex = gl.texture((1024, 1024), 4)
        fbo = gl.framebuffer(color_attachments=[tex])
        samples = [(*_probe(gl, fbo, 4), *_probe(gl, fbo, 32)) for _ in range(repeats)]
        fbo.release()
        tex.release()
    except Exception:
        return "fenced-cpu"
    return choose_timer_mode(samples)


def choose_timer_mode(samples: list[tuple[int, int, int, int]]) -> str:
    """Judge probes `(small query ns, small wall ns, large query ns, large wall ns)`.

    Plausible means, in every sample: never a sentinel value; never longer than the
    fenced wall time around the same work; for the large probe, at least a quarter of
    that wall time (the GPU work dominates it); and growing with the work (8x the clears
    must read at least 3x longer). llvmpipe answers with sentinels or with a few
    microseconds for milliseconds of work.
    """
    if not samples:
        return "fenced-cpu"
    for small, small_wall, large, large_wall in samples:
        if small in _GARBAGE or large in _GARBAGE:
            return "fenced-cpu"
        if not (0 < small <= small_wall * 1.5 and 0 < large <= large_wall * 1.5):
            return "fenced-cpu"
        if large < 3 * small or large < 0.25 * large_wall:
            return "fenced-cpu"
    return "timer-query"


def _probe(gl: moderngl.Context, fbo: Any, clears: int) -> tuple[int, int]:
    """Time `clears` full clears with a query and with fences; return (query ns, wall ns)."""
    query = gl.query(time=True)
    gl.finish()
    start = time.perf_counter_ns()
    with query:
        for i in range(clears):
            fbo.clear(0.1 * (i % 10), 0.5, 0.5, 1.0)
    gl.finish()
    return int(query.elapsed), time.perf_counter_ns() - start


class PassTimer:
    """Measures each pass's GPU time in the mode chosen at start and reports to a Profiler."""

    def __init__(self, gl: moderngl.Context, profiler: Profiler, mode: str | None = None) -> None:
        self.gl = gl
        self.profiler = profiler
        self.mode = mode or detect_timer_mode(gl)
        profiler.gpu_mode = self.mode
        self._queries: dict[str, Any] = {}
        self._pending: list[tuple[str, Any, int]] = []
        self._start: dict[str, int] = {}

    def begin(self, name: str) -> None:
        """Start timing pass `name`."""
        if self.mode == "timer-query":
            q = self._queries.get(name) or self.gl.query(time=True)
            self._queries[name] = q
            q.__enter__()
            self._start[name] = time.perf_counter_ns()
        else:
            self.gl.finish()
            self._start[name] = time.perf_counter_ns()

    def end(self, name: str) -> None:
        """Stop timing pass `name` and record the span."""
        if self.mode == "timer-query":
            q = self._queries[name]
            q.__exit__(None, None, None)
            self.profiler.add("gpu", name, self._start[name], int(q.elapsed))
        else:
            self.gl.finish()
            end = time.perf_counter_ns()
            self.profiler.add("gpu", name, self._start[name], end - self._start[name])
