"""Profiler: valid Chrome trace with one event per system per frame, summary, chart."""

import json

import pytest
from PIL import Image

from game.commands.profile import profile_app
from game.scene import build_app

pytestmark = pytest.mark.gl


def test_trace_has_one_event_per_system_and_pass_per_frame(gl_ctx, tmp_path):
    frames = 6
    app = build_app(gl=gl_ctx, size=(64, 40), profile=True, use_entry_points=False)
    try:
        paths = profile_app(app, frames, tmp_path)
        systems = [s.name for s in app.order]
        passes = [p.name for p in app.compiled.passes]
    finally:
        app.close()
    trace = json.loads(paths["trace"].read_text())
    events = [e for e in trace["traceEvents"] if e["ph"] == "X"]
    for cat, names in (("system", systems), ("pass", passes), ("gpu", passes)):
        for name in names:
            per = [e for e in events if e["cat"] == cat and e["name"] == name]
            assert sorted(e["args"]["frame"] for e in per) == list(range(frames)), (cat, name)
            assert all(e["dur"] >= 0 for e in per)
    assert trace["otherData"]["gpu_timing"] in ("timer-query", "fenced-cpu")
    summary = paths["summary"].read_text()
    assert "median ms" in summary and "p95 ms" in summary and "lighting" in summary
    assert Image.open(paths["chart"]).size[0] > 100
    frame_ms = {e["args"]["frame"]: e["dur"] / 1e3 for e in events if e["cat"] == "frame"}
    for f, parts in app.profiler.frame_breakdown().items():
        assert sum(parts.values()) <= frame_ms[f] * 1.02  # nested spans are not counted twice
        assert sum(parts.values()) >= frame_ms[f] * 0.5


def test_llvmpipe_timer_queries_are_detected(gl_ctx):
    from engine.gpu.timers import SOFTWARE_RENDERERS, detect_timer_mode

    mode = detect_timer_mode(gl_ctx)
    if any(n in gl_ctx.info["GL_RENDERER"].lower() for n in SOFTWARE_RENDERERS):
        assert mode == "fenced-cpu"  # by name: no probe, so no load can change it
    else:
        assert mode in ("timer-query", "fenced-cpu")


# (small query, small wall, large query, large wall) in ns, as probes answered
LLVMPIPE_SENTINELS = [(0xFFFFFFFF, 900_000, 0xFFFFFFFF, 6_000_000)] * 3
LLVMPIPE_TINY = [(2_000, 800_000, 2_100, 5_900_000)] * 3
LOADED_CPU_LOOKS_PLAUSIBLE = [(400_000, 800_000, 3_000_000, 6_000_000)] * 3
GPU = [(50_000, 120_000, 400_000, 520_000), (52_000, 130_000, 410_000, 600_000),
       (49_000, 110_000, 398_000, 515_000)]
GPU_ONE_BAD = GPU[:2] + [(50_000, 120_000, 0, 520_000)]


def test_timer_decision_on_recorded_samples():
    from engine.gpu.timers import choose_timer_mode

    assert choose_timer_mode(LLVMPIPE_SENTINELS) == "fenced-cpu"
    assert choose_timer_mode(LLVMPIPE_TINY) == "fenced-cpu"
    assert choose_timer_mode(GPU) == "timer-query"
    assert choose_timer_mode(GPU_ONE_BAD) == "fenced-cpu"
    assert choose_timer_mode([]) == "fenced-cpu"
    # numbers alone cannot tell a loaded CPU rasterizer from a GPU: hence the renderer name
    assert choose_timer_mode(LOADED_CPU_LOOKS_PLAUSIBLE) == "timer-query"


def test_the_chart_labels_every_colour_and_the_wait_for_the_gpu(tmp_path):
    import numpy as np

    from engine.profiler import FENCE_WAITS, OTHER, Profiler, Span, group_small, span_label

    prof = Profiler(gpu_mode="fenced-cpu")
    t = 0
    for f in range(6):  # 40 passes, each with its CPU and GPU span, inside one system
        start = t
        for i in range(40):
            d = (i + 1) * 10_000
            prof.spans.append(Span(f, "gpu", f"p{i:02d}", t, d + 500_000))
            prof.spans.append(Span(f, "pass", f"p{i:02d}", t + 1_000, d))
            t += d + 501_000
        prof.spans.append(Span(f, "system", "present", start, t - start))
        prof.spans.append(Span(f, "frame", "frame", start, t - start))
    grouped, names = group_small(prof.frame_breakdown(), 10)
    assert len(names) == 10 and names[-1] == OTHER and ("gpu", FENCE_WAITS) in names
    for f, parts in prof.frame_breakdown().items():  # grouping loses no time
        assert abs(sum(grouped[f].values()) - sum(parts.values())) < 1e-9
    assert span_label(("gpu", FENCE_WAITS)) == "waiting for the GPU (fences)"
    path = tmp_path / "frames.png"
    prof.frame_chart(path, width=600, height=400)
    img = np.asarray(Image.open(path).convert("RGB"))
    bars, legend = img[:, 40:590], img[:, 608:620]  # the plots; the legend's swatches
    swatches = {tuple(c) for c in legend.reshape(-1, 3)} - {(255, 255, 255)}
    drawn = {tuple(c) for c in bars.reshape(-1, 3)} - {(255, 255, 255), (0, 0, 0)}
    unlabelled = {c for c in drawn if c not in swatches}
    # text is drawn in greys; bars are flat colours (`other` a grey too) that the legend shows
    big = [c for c in unlabelled if (len(set(c)) > 1 or c == (190, 190, 190))
           and (bars.reshape(-1, 3) == c).all(axis=1).sum() > 40]
    assert not big, big
    assert len(swatches) <= 2 * ((200 - 10) // 14)  # each panel's legend fits its height
