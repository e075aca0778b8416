"""Frame profiler: CPU spans per system and per pass, GPU spans per pass, and what each pass
submitted.

Spans are recorded per frame as (category, name, start, duration), and per pass the draw
calls, instances, triangles, state changes, program and texture binds it made
(engine.gpu.draw_stats). The recording is written as a Chrome trace (`trace.json`, opens
in Perfetto: the counts in each pass's args and as per-frame counter tracks), a text
summary with median and p95 per span and the submitted counts per pass and frame, and a
stacked bar chart of the frame-time breakdown (`frames.png`). `read_profile` reads a written folder back
(`terra profile --compare`, engine.profile_compare).
"""

from __future__ import annotations

import json
import math
import time
from collections import defaultdict
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image, ImageDraw

from engine.atomic import atomic_path, atomic_write_bytes
from engine.gpu.draw_stats import COUNTS, DrawCounts

__all__ = ["Span", "Profiler", "read_profile", "FENCE_WAITS", "span_colours", "draw_frame_bars",
           "draw_legend", "group_small", "span_label", "OTHER"]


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
    counts: list[tuple[int, str, DrawCounts]] = field(default_factory=list)  # frame, pass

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

    def count(self, name: str, counts: DrawCounts) -> None:
        """Record what pass `name` submitted in the current frame."""
        if self.enabled:
            self.counts.append((self.frame, name, counts))

    keep_frames: int = 0  # > 0: drop spans older than that many frames (a live HUD)

    def next_frame(self) -> None:
        """Start the next frame's spans (and forget old ones when `keep_frames` is set)."""
        self.frame += 1
        if self.keep_frames and self.spans and self.spans[0].frame < self.frame - 2 * self.keep_frames:
            oldest = self.frame - self.keep_frames
            self.spans = [s for s in self.spans if s.frame >= oldest]
            self.counts = [c for c in self.counts if c[0] >= oldest]

    def last_frame(self, category: str) -> dict[str, float]:
        """Milliseconds per span name of `category` in the last completed frame."""
        out: dict[str, float] = {}
        for s in reversed(self.spans):
            if s.frame < self.frame - 1:
                break
            if s.frame == self.frame - 1 and s.category == category:
                out[s.name] = out.get(s.name, 0.0) + s.duration_ns / 1e6
        return out

    def frame_counts(self) -> dict[int, DrawCounts]:
        """What each frame submitted: the sum over its passes."""
        out: dict[int, DrawCounts] = {}
        for frame, _, c in self.counts:
            out.setdefault(frame, DrawCounts()).add(c)
        return out

    def last_frame_counts(self) -> DrawCounts | None:
        """What the last completed frame submitted (None: not counted)."""
        last = self.frame - 1
        total: DrawCounts | None = None
        for frame, _, c in reversed(self.counts):  # newest first: stop at older frames
            if frame < last:
                break
            if frame == last:
                total = total or DrawCounts()
                total.add(c)
        return total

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
        per_pass = {(f, name): c for f, name, c in self.counts}
        frame_start: dict[int, int] = {}
        for s in self.spans:
            args: dict[str, object] = {"frame": s.frame}
            if s.category == "pass" and (s.frame, s.name) in per_pass:
                args.update(per_pass[(s.frame, s.name)].as_dict())
            events.append({
                "ph": "X", "pid": 1, "tid": tids.get(s.category, 4), "cat": s.category,
                "name": s.name, "ts": (s.start_ns - t0) / 1e3, "dur": s.duration_ns / 1e3,
                "args": args,
            })
            frame_start[s.frame] = min(frame_start.get(s.frame, s.start_ns), s.start_ns)
        for f, total in sorted(self.frame_counts().items()):  # one counter track per count
            ts = (frame_start.get(f, t0) - t0) / 1e3
            for key, value in total.as_dict().items():
                events.append({"ph": "C", "pid": 1, "name": key, "ts": ts,
                               "args": {key: value}})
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
        return "\n".join(lines) + "\n" + self.counts_summary()

    def counts_summary(self) -> str:
        """Median per frame of what each pass and the whole frame submitted ('' if uncounted)."""
        frames = self.frame_counts()
        if not frames:
            return ""
        heads = ("draws", "instances", "triangles", "states", "programs", "textures")
        lines = ["", f"submitted per frame (median of {len(frames)} frames)",
                 f"{'pass':41} " + " ".join(f"{h:>10}" for h in heads)]
        rows: dict[str, list[DrawCounts]] = defaultdict(list)
        for _, name, c in self.counts:
            rows[name].append(c)
        order = list(dict.fromkeys(name for _, name, _ in self.counts))
        for name, values in [*((n, rows[n]) for n in order), ("frame", list(frames.values()))]:
            medians = [np.median([getattr(c, k) for c in values]) for k in COUNTS]
            lines.append(f"{name:41} " + " ".join(f"{m:10.0f}" for m in medians))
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
        system keeps only its own time outside the passes. With fenced GPU
        timing, the fences that wait for each pass's GPU work also run inside
        that system; their time is `("gpu", FENCE_WAITS)`, not the system's.
        """
        out: dict[int, dict[tuple[str, str], float]] = defaultdict(dict)
        fenced = self.gpu_mode == "fenced-cpu"  # gpu spans are then CPU wall intervals
        inner: dict[int, list[Span]] = defaultdict(list)
        for s in self.spans:
            if s.category == "pass" or (fenced and s.category == "gpu"):
                inner[s.frame].append(s)
        for s in self.spans:
            if s.category not in ("system", "pass"):
                continue
            ms = s.duration_ns / 1e6
            row = out[s.frame]
            if s.category == "system":
                end = s.start_ns + s.duration_ns
                nested = [p for p in inner.get(s.frame, ())
                          if p.start_ns >= s.start_ns and p.start_ns + p.duration_ns <= end]
                covered = _union_ns(nested)
                ms = max(0.0, (s.duration_ns - covered) / 1e6)
                if fenced and nested:
                    waits = covered - _union_ns([p for p in nested if p.category == "pass"])
                    key_w = ("gpu", FENCE_WAITS)
                    row[key_w] = row.get(key_w, 0.0) + max(0, waits) / 1e6
            key = (s.category, s.name)
            row[key] = row.get(key, 0.0) + ms
        return dict(out)

    def gpu_breakdown(self) -> dict[int, dict[tuple[str, str], float]]:
        """Milliseconds of GPU time per frame and pass (the `gpu` spans)."""
        out: dict[int, dict[tuple[str, str], float]] = defaultdict(dict)
        for s in self.spans:
            if s.category == "gpu":
                row = out[s.frame]
                row[("gpu", s.name)] = row.get(("gpu", s.name), 0.0) + s.duration_ns / 1e6
        return dict(out)

    def frame_chart(self, path: Path, width: int = 900, height: int = 560) -> None:
        """Draw two panels of stacked bars, one bar per frame: where the CPU's frame time went
        (systems' own time, passes, the wait for the GPU), and the GPU time per pass.

        Each panel shows as many of its largest spans as its legend has lines for, and the
        rest as one grey `other`, so every colour in it has a label.
        """
        legend_w = 260
        img = Image.new("RGB", (width + legend_w, height), (255, 255, 255))
        draw = ImageDraw.Draw(img)
        gpu = self.gpu_breakdown()
        timing = {"fenced-cpu": "fenced wall time", "timer-query": "timer queries"}.get(
            self.gpu_mode, self.gpu_mode)
        panels = [(self.frame_breakdown(), "CPU: frame time by system and pass")]
        if gpu:
            panels.append((gpu, f"GPU time per pass ({timing})"))
        panel_h = height // len(panels)
        for i, (per_frame, title) in enumerate(panels):
            if not per_frame:
                continue
            box = (0, i * panel_h, width, (i + 1) * panel_h)
            grouped, names = group_small(per_frame, max(1, (panel_h - 10) // 14))
            colours = {**span_colours([k for k in names if k != OTHER]), OTHER: (190, 190, 190)}
            top = max(sum(parts.values()) for parts in grouped.values()) or 1.0
            draw_frame_bars(draw, grouped, names, colours, top, box, title)
            spans = {k for parts in per_frame.values() for k in parts}
            others = len(spans) - len(names) + 1  # what `other` holds, when it is drawn
            draw_legend(draw, [span_label(k, others) for k in names],
                        [colours[k] for k in names], (width, i * panel_h), panel_h)
        img.save(path)


OTHER = ("", "other")  # the spans a chart groups together


def group_small(per_frame: dict[int, dict[tuple[str, str], float]], keep: int
                ) -> tuple[dict[int, dict[tuple[str, str], float]], list[tuple[str, str]]]:
    """Keep the spans with the most time over all frames, `keep` lines' worth, and add the
    rest up as `OTHER`; return the frames and the names to draw, largest first."""
    totals: dict[tuple[str, str], float] = defaultdict(float)
    for parts in per_frame.values():
        for k, v in parts.items():
            totals[k] += v
    ranked = sorted(totals, key=lambda k: (-totals[k], k))
    if len(ranked) <= keep:
        return per_frame, ranked
    kept = set(ranked[: keep - 1])
    out = {f: {k: v for k, v in parts.items() if k in kept} for f, parts in per_frame.items()}
    for f, parts in per_frame.items():
        out[f][OTHER] = sum(v for k, v in parts.items() if k not in kept)
    return out, [k for k in ranked if k in kept] + [OTHER]


def span_label(key: tuple[str, str], others: int = 0) -> str:
    """A chart's label for a span: the fence waits say what they are."""
    if key == OTHER:
        return f"other ({others} spans)"
    if key == ("gpu", FENCE_WAITS):
        return "waiting for the GPU (fences)"
    return f"{key[0]}:{key[1]}"


FENCE_WAITS = "fence waits"  # frame_breakdown's name for fenced GPU time outside the passes


def _union_ns(spans: list[Span]) -> int:
    """Nanoseconds covered by the union of the spans' intervals."""
    total, reach = 0, None
    for s in sorted(spans, key=lambda s: s.start_ns):
        end = s.start_ns + s.duration_ns
        if reach is None or s.start_ns >= reach:
            total += s.duration_ns
            reach = end
        elif end > reach:
            total += end - reach
            reach = end
    return total


def read_profile(folder: Path) -> Profiler:
    """The spans of a profile folder as `Profiler.write` left it (its `trace.json`).

    Refuses, with a `TerraError` naming the file and the event, a path that is not a folder,
    a folder without `trace.json`, and a trace that is not JSON, lacks the fields written
    here, or has a non-finite, negative or non-numeric time.
    """
    from engine.errors import TerraError
    from engine.textfile import read_text

    folder = Path(folder)
    if not folder.is_dir():
        what = "no such folder" if not folder.exists() else "not a folder"
        raise TerraError(f"profile {folder}: {what}; expected a folder written by terra profile")
    path = folder / "trace.json"
    if not path.exists():
        raise TerraError(f"profile {folder}: not a profile (no trace.json; "
                         "terra profile --out writes one)")
    try:
        doc = json.loads(read_text(path, "profile trace"))
    except json.JSONDecodeError as exc:
        raise TerraError(f"{path}: not valid JSON (line {exc.lineno}: {exc.msg})") from None
    events = doc.get("traceEvents") if isinstance(doc, dict) else None
    if not isinstance(events, list):
        raise TerraError(f"{path}: not a profile trace (no traceEvents list)")
    other = doc.get("otherData")
    mode = other.get("gpu_timing") if isinstance(other, dict) else None
    prof = Profiler(gpu_mode=mode if isinstance(mode, str) else "unknown")
    for i, ev in enumerate(events):
        if not isinstance(ev, dict):
            raise TerraError(f"{path}: event {i}: expected an object")
        if ev.get("ph") != "X":
            continue
        cat, name, args = ev.get("cat"), ev.get("name"), ev.get("args")
        if not isinstance(cat, str) or not isinstance(name, str):
            raise TerraError(f"{path}: event {i}: expected text in cat and name")
        frame = args.get("frame") if isinstance(args, dict) else None
        if not isinstance(frame, int) or isinstance(frame, bool) or not 0 <= frame < 2**31:
            raise TerraError(f"{path}: event {i} ({cat} {name}): expected a frame number "
                             "in args.frame")
        times = []
        for key in ("ts", "dur"):
            value = ev.get(key)
            if (not isinstance(value, (int, float)) or isinstance(value, bool)
                    or not math.isfinite(value) or not 0 <= value < 1e15):
                raise TerraError(f"{path}: event {i} ({cat} {name}): {key} is {value!r}, "
                                 "expected a finite number of microseconds >= 0")
            times.append(round(value * 1e3))
        prof.spans.append(Span(frame, cat, name, times[0], times[1]))
    if not prof.spans:
        raise TerraError(f"{path}: the trace has no spans")
    return prof


Colour = tuple[int, int, int]


def span_colours(names: list[tuple[str, str]]) -> dict[tuple[str, str], Colour]:
    """A fixed colour per (category, name): the same span has the same colour in every chart."""
    import zlib

    out: dict[tuple[str, str], Colour] = {}
    for key in names:
        rng = np.random.default_rng(zlib.crc32(f"{key[0]}:{key[1]}".encode()))
        r, g, b = (int(c) for c in rng.integers(40, 220, 3))
        out[key] = (r, g, b)
    return out


def draw_frame_bars(draw: Any, per_frame: dict[int, dict[tuple[str, str], float]],
                    names: list[tuple[str, str]], colours: dict[tuple[str, str], Colour],
                    top: float, box: tuple[int, int, int, int], title: str = "") -> None:
    """Stacked bars, one per frame of `per_frame`, scaled so `top` ms fills `box` (x0, y0, x1, y1)."""
    x_left, y_top, x_right, y_bottom = box
    frames = sorted(per_frame)
    plot_h, margin = y_bottom - 40, x_left + 30
    bar_w = max(1, (x_right - margin) // max(1, len(frames)))
    for i, f in enumerate(frames):
        y = float(plot_h)
        for key in names:
            h = per_frame[f].get(key, 0.0) / top * (plot_h - y_top - 10 - (14 if title else 0))
            x0 = margin + i * bar_w
            draw.rectangle([x0, y - h, x0 + bar_w - 1, y], fill=colours[key])
            y -= h
    draw.line([margin, plot_h, x_right, plot_h], fill=(0, 0, 0))
    draw.text((x_left + 2, y_top + 2), f"{top:.1f} ms" + (f"   {title}" if title else ""),
              fill=(0, 0, 0))
    if frames:
        draw.text((margin, plot_h + 8), f"frames {frames[0]}..{frames[-1]}", fill=(0, 0, 0))


def draw_legend(draw: Any, labels: list[str], colours: list[Colour], at: tuple[int, int],
                height: int) -> None:
    """One swatch and label per line from `at` down, as many as fit in `height`."""
    x, y = at
    for j, (label, colour) in enumerate(list(zip(labels, colours, strict=True))[: (height - 10) // 14]):
        y0 = y + 6 + j * 14
        draw.rectangle([x + 8, y0, x + 18, y0 + 10], fill=colour)
        draw.text((x + 24, y0 - 1), label, fill=(0, 0, 0))
