"""Frame profiler: CPU spans per system and per pass, GPU spans per pass.

Spans are recorded per frame as (category, name, start, duration). The
recording is written as a Chrome trace (`trace.json`, opens in Perfetto), a
text summary with median and p95 per span, and a stacked bar chart of the
frame-time breakdown (`frames.png`).
"""

from __future__ import annotations

import json
import time
from collections import defaultdict
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from engine.atomic import atomic_path, atomic_write_bytes

__all__ = ["Span", "Profiler"]


@dataclass(slots=True)
class Span:
    """One timed piece of work in one frame."""

    frame: int
    category: str  # "system", "pass", "gpu" or "frame"
    name: str
    start_ns: int
    duration_ns: int


@dataclass
class Profiler:
    """Collects spans while `enabled`; cheap no-op context managers otherwise."""

    enabled: bool = False
    frame: int = 0
    spans: list[Span] = field(default_factory=list)
    gpu_mode: str = "off"  # "timer-query", "fenced-cpu" or "off"

    @contextmanager
    def span(self, category: str, name: str) -> Iterator[None]:
        """Time the body as one span of `category` named `name` in the current frame."""
        if not self.enabled:
            yield
            return
        start = time.perf_counter_ns()
        try:
            yield
        finally:
            self.spans.append(
                Span(self.frame, category, name, start, time.perf_counter_ns() - start)
            )

    def add(self, category: str, name: str, start_ns: int, duration_ns: int) -> None:
        """Record a span measured elsewhere (GPU timer queries)."""
        if self.enabled:
            self.spans.append(Span(self.frame, category, name, start_ns, duration_ns))

    keep_frames: int = 0  # > 0: drop spans older than that many frames (a live HUD)

    def next_frame(self) -> None:
        """Start the next frame's spans (and forget old ones when `keep_frames` is set)."""
        self.frame += 1
        if self.keep_frames and self.spans and self.spans[0].frame < self.frame - 2 * self.keep_frames:
            oldest = self.frame - self.keep_frames
            self.spans = [s for s in self.spans if s.frame >= oldest]

    def last_frame(self, category: str) -> dict[str, float]:
        """Milliseconds per span name of `category` in the last completed frame."""
        out: dict[str, float] = {}
        for s in reversed(self.spans):
            if s.frame < self.frame - 1:
                break
            if s.frame == self.frame - 1 and s.category == category:
                out[s.name] = out.get(s.name, 0.0) + s.duration_ns / 1e6
        return out

    # --- reports ---------------------------------------------------------

    def durations(self) -> dict[tuple[str, str], list[float]]:
        """Milliseconds per (category, name), one entry per span, in frame order."""
        out: dict[tuple[str, str], list[float]] = defaultdict(list)
        for s in self.spans:
            out[(s.category, s.name)].append(s.duration_ns / 1e6)
        return dict(out)

    def chrome_trace(self) -> dict[str, object]:
        """The spans as a Chrome trace-event document (complete events, µs)."""
        t0 = min((s.start_ns for s in self.spans), default=0)
        tids = {"frame": 0, "system": 1, "pass": 2, "gpu": 3}
        events: list[dict[str, object]] = [
            {"ph": "M", "pid": 1, "tid": tid, "name": "thread_name", "args": {"name": cat}}
            for cat, tid in tids.items()
        ]
        for s in self.spans:
            events.append({
                "ph": "X", "pid": 1, "tid": tids.get(s.category, 4), "cat": s.category,
                "name": s.name, "ts": (s.start_ns - t0) / 1e3, "dur": s.duration_ns / 1e3,
                "args": {"frame": s.frame},
            })
        return {"traceEvents": events, "displayTimeUnit": "ms",
                "otherData": {"gpu_timing": self.gpu_mode}}

    def summary(self) -> str:
        """Median and p95 in milliseconds per span, grouped by category."""
        lines = [f"gpu timing: {self.gpu_mode}", f"{'category':8} {'name':32} "
                 f"{'count':>6} {'median ms':>10} {'p95 ms':>10}"]
        for (cat, name), values in sorted(self.durations().items()):
            arr = np.asarray(values)
            lines.append(f"{cat:8} {name:32} {arr.size:6d} {np.median(arr):10.3f} "
                         f"{np.percentile(arr, 95):10.3f}")
        return "\n".join(lines) + "\n"

    def write(self, out_dir: Path) -> dict[str, Path]:
        """Write trace.json, summary.txt and frames.png into `out_dir`; return their paths."""
        out_dir.mkdir(parents=True, exist_ok=True)
        paths = {"trace": out_dir / "trace.json", "summary": out_dir / "summary.txt",
                 "chart": out_dir / "frames.png"}

        atomic_write_bytes(paths["trace"], json.dumps(self.chrome_trace()).encode())
        atomic_write_bytes(paths["summary"], self.summary().encode())
        with atomic_path(paths["chart"]) as tmp:
            self.frame_chart(tmp)
        return paths

    def frame_breakdown(self) -> dict[int, dict[tuple[str, str], float]]:
        """Milliseconds per frame and (category, name), without double counting.

        Pass spans run inside the system that executes the graph; that
        system keeps only its own time outside the passes.
        """
        out: dict[int, dict[tuple[str, str], float]] = defaultdict(dict)
        passes = [s for s in self.spans if s.category == "pass"]
        for s in self.spans:
            if s.category not in ("system", "pass"):
                continue
            ms = s.duration_ns / 1e6
            if s.category == "system":
                end = s.start_ns + s.duration_ns
                inner = sum(p.duration_ns for p in passes if p.frame == s.frame
                            and p.start_ns >= s.start_ns and p.start_ns + p.duration_ns <= end)
                ms = max(0.0, (s.duration_ns - inner) / 1e6)
            key = (s.category, s.name)
            out[s.frame][key] = out[s.frame].get(key, 0.0) + ms
        return dict(out)

    def frame_chart(self, path: Path, width: int = 900, height: int = 420) -> None:
        """Draw a stacked bar per frame: one colour per system/pass (CPU time)."""
        per_frame = self.frame_breakdown()
        names = sorted({k for parts in per_frame.values() for k in parts})
        frames = sorted(per_frame)
        legend_w = 240
        img = Image.new("RGB", (width + legend_w, height), (255, 255, 255))
        draw = ImageDraw.Draw(img)
        if not frames:
            img.save(path)
            return
        top = max(sum(per_frame[f].values()) for f in frames) or 1.0
        rng = np.random.default_rng(7)
        colours = {k: tuple(int(c) for c in rng.integers(40, 220, 3)) for k in names}
        plot_h, margin = height - 40, 30
        bar_w = max(1, (width - margin) // len(frames))
        for i, f in enumerate(frames):
            y = float(plot_h)
            for key in names:
                h = per_frame[f].get(key, 0.0) / top * (plot_h - 10)
                x0 = margin + i * bar_w
                draw.rectangle([x0, y - h, x0 + bar_w - 1, y], fill=colours[key])
                y -= h
        draw.line([margin, plot_h, width, plot_h], fill=(0, 0, 0))
        draw.text((2, 2), f"{top:.1f} ms", fill=(0, 0, 0))
        draw.text((margin, plot_h + 8), f"frames 0..{len(frames) - 1}", fill=(0, 0, 0))
        for j, key in enumerate(names[: (height - 10) // 14]):
            y0 = 6 + j * 14
            draw.rectangle([width + 8, y0, width + 18, y0 + 10], fill=colours[key])
            draw.text((width + 24, y0 - 1), f"{key[0]}:{key[1]}", fill=(0, 0, 0))
        img.save(path)
