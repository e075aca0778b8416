"""`terra profile --compare`: the statistics on synthetic profiles, the report, the chart, bad
input; and the end-to-end path on real tiny runs."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from engine.profile_compare import compare_profiles, per_frame_samples
from engine.profiler import FENCE_WAITS, Profiler, Span, read_profile
from game.cli import main

PASSES = {"sky": 0.5, "shadow.terrain": 2.0, "gbuffer": 8.0, "lighting": 3.0, "tonemap": 0.4}
SYSTEMS = {"input": 0.03, "sph": 6.0, "view": 0.5}
CHANGED = {("pass", "gbuffer"), ("gpu", "gbuffer"), ("frame", "frame"),
           ("gpu", FENCE_WAITS)}  # what a slower gbuffer may move: its rows and the sums


def synthetic(seed: int, frames: int = 120, scale: dict[str, float] | None = None,
              redraw_scale: float = 1.0, bursts: float = 0.04) -> Profiler:
    """A fenced-cpu profile like a loaded llvmpipe run: lognormal noise per span, bursts of
    load that slow a few frames in a row by 2-5x, and shadow work that redraws on the same
    fifth of the frames in every run (`redraw_scale` scales its cost there)."""
    rng = np.random.default_rng(seed)
    scale = scale or {}
    prof = Profiler(gpu_mode="fenced-cpu")
    t, burst_left, load = 0, 0, 1.0
    for f in range(frames):
        if burst_left == 0 and rng.random() < bursts:
            burst_left, load = int(rng.integers(1, 6)), float(rng.uniform(2, 5))
        factor = load if burst_left else 1.0
        burst_left = max(0, burst_left - 1)
        frame_start = t

        def ms(mean: float, factor: float = factor) -> int:
            return int(mean * factor * rng.lognormal(0.0, 0.15) * 1e6)

        for name, mean in SYSTEMS.items():
            d = ms(mean)
            prof.spans.append(Span(f, "system", name, t, d))
            t += d
        present = t
        for name, mean in PASSES.items():
            if name.startswith("shadow"):  # cached: redrawn on a fifth of the frames
                mean = mean * 10 * redraw_scale if (f * 7) % 5 == 0 else 0.02
            gpu = ms(mean * scale.get(name, 1.0))
            cpu = int(gpu * 0.6)
            prof.spans.append(Span(f, "gpu", name, t, gpu))
            prof.spans.append(Span(f, "pass", name, t + 1000, cpu))
            t += gpu + 2000
        t += ms(0.2)  # the present system's own work
        prof.spans.append(Span(f, "system", "present", present, t - present))
        prof.spans.append(Span(f, "frame", "frame", frame_start, t - frame_start))
        t += 1000
    return prof


def flagged(changes) -> set[tuple[str, str]]:  # type: ignore[no-untyped-def]
    return {c.key for c in changes if c.verdict in ("slower", "faster")}


@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5, 6])
def test_two_runs_of_the_same_code_show_no_change(seed):
    changes = compare_profiles(synthetic(seed), synthetic(seed + 100))
    assert flagged(changes) == set()
    assert len(changes) == 1 + (len(SYSTEMS) + 1) + 2 * len(PASSES) + 1  # every span compared


def test_a_slower_pass_is_flagged_and_nothing_else():
    changes = compare_profiles(synthetic(7), synthetic(8, scale={"gbuffer": 1.3}))
    found = flagged(changes)
    assert {("pass", "gbuffer"), ("gpu", "gbuffer")} <= found <= CHANGED
    gbuffer = next(c for c in changes if c.key == ("gpu", "gbuffer"))
    assert gbuffer.verdict == "slower" and 1.15 < gbuffer.median_ratio < 1.45
    faster = compare_profiles(synthetic(8, scale={"gbuffer": 1.3}), synthetic(7))
    assert next(c for c in faster if c.key == ("gpu", "gbuffer")).verdict == "faster"


def test_cached_work_that_costs_more_when_it_runs_is_flagged_though_its_median_is_not():
    a, b = synthetic(9), synthetic(10, redraw_scale=3.0)
    changes = compare_profiles(a, b)
    shadow = next(c for c in changes if c.key == ("gpu", "shadow.terrain"))
    assert shadow.a and shadow.b and math.isclose(shadow.b[0], shadow.a[0], rel_tol=0.3)
    assert shadow.verdict == "slower"
    assert {("gpu", "shadow.terrain"), ("pass", "shadow.terrain")} <= flagged(changes)
    assert flagged(changes) <= CHANGED | {("pass", "shadow.terrain"), ("gpu", "shadow.terrain")}


def test_runs_of_different_lengths_are_compared_unpaired():
    assert flagged(compare_profiles(synthetic(22), synthetic(23, frames=90))) == set()
    changes = compare_profiles(synthetic(22), synthetic(23, frames=90, scale={"gbuffer": 1.3}))
    assert {("pass", "gbuffer"), ("gpu", "gbuffer")} <= flagged(changes) <= CHANGED


@pytest.mark.slow
def test_long_runs_are_compared_in_bounded_work():
    a, b = synthetic(24, frames=20_000), synthetic(25, frames=19_000, scale={"gbuffer": 1.2})
    assert {("pass", "gbuffer"), ("gpu", "gbuffer")} <= flagged(compare_profiles(a, b)) <= CHANGED


def test_changes_below_the_threshold_are_not_flagged():
    a = synthetic(11, frames=400, bursts=0.0)
    b = synthetic(12, frames=400, scale={"lighting": 1.05}, bursts=0.0)
    lighting = next(c for c in compare_profiles(a, b) if c.key == ("gpu", "lighting"))
    assert lighting.p < 0.01 and lighting.verdict == ""  # real, but under 10%
    assert next(c for c in compare_profiles(a, b, min_change=0.02)
                if c.key == ("gpu", "lighting")).verdict == "slower"


def test_different_gpu_timing_is_noted(tmp_path, capsys):
    a = _write(synthetic(21, frames=12), tmp_path / "a")
    other = synthetic(22, frames=12)
    other.gpu_mode = "timer-query"
    b = _write(other, tmp_path / "b")
    assert main(["profile", "--compare", str(a), str(b), "--out", str(tmp_path / "c")]) == 0
    assert "gpu timing differs (A fenced-cpu, B timer-query)" in capsys.readouterr().out


def test_a_span_in_one_run_only_is_named_and_few_frames_are_not_tested():
    a = synthetic(13, frames=30)
    b = synthetic(14, frames=30)
    b.spans = [s for s in b.spans if s.name != "tonemap"]
    by_key = {c.key: c for c in compare_profiles(a, b)}
    assert by_key[("gpu", "tonemap")].verdict == "only in A"
    few = compare_profiles(synthetic(13, frames=8), synthetic(14, frames=8, scale={"gbuffer": 3}))
    assert flagged(few) == set() and all(math.isnan(c.p) for c in few)


def test_fence_waits_are_not_the_time_of_the_system_that_runs_the_passes():
    prof = synthetic(15, frames=3)
    parts = prof.frame_breakdown()
    for f, row in parts.items():
        gpu = sum(s.duration_ns for s in prof.spans if s.frame == f and s.category == "gpu")
        cpu = sum(s.duration_ns for s in prof.spans if s.frame == f and s.category == "pass")
        assert math.isclose(row[("gpu", FENCE_WAITS)], (gpu - cpu) / 1e6, rel_tol=1e-9)
        assert row[("system", "present")] < 0.2 * row[("pass", "gbuffer")]
    samples = per_frame_samples(prof, warmup=1)
    assert all(len(v) == 2 for v in samples.values())


def _write(prof: Profiler, folder: Path) -> Path:
    prof.write(folder)
    return folder


def test_cli_compares_and_draws_both_runs_side_by_side(tmp_path, capsys):
    a = _write(synthetic(16), tmp_path / "a")
    b = _write(synthetic(17, scale={"gbuffer": 1.5}), tmp_path / "b")
    assert main(["profile", "--compare", str(a), str(b), "--out", str(tmp_path / "c")]) == 0
    out = capsys.readouterr().out
    assert "A median" in out and "B p95" in out
    row = next(line for line in out.splitlines() if line.startswith("gpu") and " gbuffer " in line)
    assert row.endswith("slower")
    assert (tmp_path / "c" / "compare.txt").read_text() in out
    chart = Image.open(tmp_path / "c" / "compare.png")
    assert chart.size[0] > 1000
    pixels = np.asarray(chart.convert("RGB"))
    left, right = pixels[:, 40:600], pixels[:, 740:1300]
    assert (left != 255).any(axis=2).mean() > 0.05 and (right != 255).any(axis=2).mean() > 0.05
    # the same folder twice is fine
    assert main(["profile", "--compare", str(a), str(a), "--out", str(tmp_path / "c")]) == 0
    assert "no significant change" in capsys.readouterr().out


def _trace(folder: Path, doc: object) -> Path:
    folder.mkdir()
    (folder / "trace.json").write_text(doc if isinstance(doc, str) else json.dumps(doc))
    return folder


def _event(**kw: object) -> dict[str, object]:
    ev: dict[str, object] = {"ph": "X", "cat": "pass", "name": "sky", "ts": 0.0, "dur": 1.0,
                             "args": {"frame": 0}}
    ev.update(kw)
    return ev


BAD_TRACES = {
    "not json": "{\"traceEvents\": [",
    "no events": {"displayTimeUnit": "ms"},
    "events not a list": {"traceEvents": {"a": 1}},
    "no spans": {"traceEvents": []},
    "nan duration": '{"traceEvents": [{"ph": "X", "cat": "pass", "name": "sky", "ts": 0, '
                    '"dur": NaN, "args": {"frame": 0}}]}',
    "infinite start": '{"traceEvents": [{"ph": "X", "cat": "pass", "name": "sky", '
                      '"ts": Infinity, "dur": 1, "args": {"frame": 0}}]}',
    "negative duration": {"traceEvents": [_event(dur=-3)]},
    "text duration": {"traceEvents": [_event(dur="3")]},
    "huge duration": {"traceEvents": [_event(dur=1e300)]},
    "no frame": {"traceEvents": [_event(args={})]},
    "bool frame": {"traceEvents": [_event(args={"frame": True})]},
    "no name": {"traceEvents": [_event(name=None)]},
    "event not an object": {"traceEvents": [3]},
}


@pytest.mark.parametrize("case", sorted(BAD_TRACES))
def test_bad_trace_is_one_error_line(case, tmp_path, capsys):
    good = _write(synthetic(18, frames=12), tmp_path / "good")
    bad = _trace(tmp_path / "bad", BAD_TRACES[case])
    assert main(["profile", "--compare", str(good), str(bad), "--out", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("terra profile: error: "), err
    assert "trace.json" in err[0]


def test_bad_folders_are_one_error_line(tmp_path, capsys):
    good = _write(synthetic(19, frames=12), tmp_path / "good")
    (tmp_path / "file.txt").write_text("x")
    (tmp_path / "empty").mkdir()
    (tmp_path / "dirtrace" / "trace.json").mkdir(parents=True)
    (tmp_path / "fifo").mkdir()
    os.mkfifo(tmp_path / "fifo" / "trace.json")
    (tmp_path / "binary").mkdir()
    (tmp_path / "binary" / "trace.json").write_bytes(bytes(range(256)) * 8)
    cases = {"missing": "no such folder", "file.txt": "not a folder", "empty": "not a profile",
             "dirtrace": "directory", "fifo": "not a regular file", "binary": "encoding"}
    for name, words in cases.items():
        args = ["profile", "--compare", str(tmp_path / name), str(good)]
        assert main([*args, "--out", str(tmp_path / "c")]) == 2, name
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("terra profile: error: "), (name, err)
        assert words in err[0] and name in err[0], (name, err)
    assert main(["profile", "--compare", str(good), str(good), "--warmup", "12"]) == 2
    assert "--warmup" in capsys.readouterr().err


def test_written_profile_reads_back_span_for_span(tmp_path):
    prof = synthetic(20, frames=5)
    back = read_profile(_write(prof, tmp_path / "p"))
    assert back.gpu_mode == "fenced-cpu"
    assert sorted((s.frame, s.category, s.name, s.duration_ns) for s in back.spans) == sorted(
        (s.frame, s.category, s.name, s.duration_ns) for s in prof.spans)


@pytest.mark.gl
def test_real_runs_compare_end_to_end(gl_ctx, tmp_path, capsys):
    """Two tiny real profiles through the CLI: every pass and system is reported, both drawn."""
    from game.commands.profile import profile_app
    from game.scene import build_app

    passes: list[str] = []
    for r, out in (("256", tmp_path / "a"), ("512", tmp_path / "b")):
        app = build_app(gl=gl_ctx, size=(64, 36), profile=True, use_entry_points=False,
                        config={"settings": {"shadow.resolution": r}})
        try:
            profile_app(app, 12, out)
            passes = [p.name for p in app.compiled.passes]
            systems = [s.name for s in app.order]
            fenced = app.profiler.gpu_mode == "fenced-cpu"
        finally:
            app.close()
    assert main(["profile", "--compare", str(tmp_path / "a"), str(tmp_path / "b"),
                 "--out", str(tmp_path / "c")]) == 0
    out = capsys.readouterr().out
    assert "frames compared: A 10, B 10" in out
    rows = {tuple(line.split()[:2]) for line in out.splitlines()}
    for name in passes:
        assert ("pass", name) in rows and ("gpu", name) in rows, name
    for name in systems:
        assert ("system", name) in rows, name
    assert ("frame", "frame") in rows
    assert (("gpu", "fence") in rows) == fenced  # "fence waits": fences outside the passes
    assert Image.open(tmp_path / "c" / "compare.png").size[0] > 1000
