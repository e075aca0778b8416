"""Comparing two profiles: per span, whether its time per frame changed beyond the noise.

Each run gives, per span (a system's own time, a pass's CPU time, a pass's GPU time, the
whole frame), one sample per frame: the milliseconds it took in that frame, 0 where it did
not run. The first `warmup` frames are dropped (shader compiles, first allocations).

Two tests per span, both against the spread within the runs:

- The *mean* per frame. Work that is cached and redone on some frames only (shadow tiles
  redraw when the camera's snapped centre moves, a frame in four in the demo) leaves the
  median and the ranks of most frames unchanged, so a median or rank test (Mann-Whitney)
  misses it; the mean carries its cost, and is what adds up to the frame time. Its spread
  is a circular block bootstrap: blocks of `block` neighbouring frames are resampled
  together, because load from other processes comes in bursts that slow several frames in
  a row, and resampling single frames would make such runs look more certain than they
  are. Runs of equal length are resampled at the same frames (one scene script gives the
  same views and the same cached work at the same frame), so those differences cancel.
  The bootstrap's standard error of log(mean B / mean A) gives a normal p-value.
- The *typical* frame: a sign test on the frames paired by number (see `_typical_test`),
  which a burst of load sways no more than any other frame, where the mean is swayed a lot.

Holm's correction over all the tests of a comparison keeps the chance of flagging anything
between two runs of the same code at `alpha`. A flagged change must also be at least
`min_change` (relative) and `min_ms` (absolute): on a loaded CPU rasterizer, smaller changes
between runs are real but mean nothing.

What the within-run spread cannot see is a change in load *between* the runs; compare runs
made under the same conditions (`bench/bench_frame.py --profile-out` alternates the two
contenders frame by frame for that reason).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from engine.profiler import Profiler, draw_frame_bars, draw_legend, span_colours

__all__ = ["SpanChange", "per_frame_samples", "compare_profiles", "compare_report",
           "compare_chart", "CATEGORIES"]

Key = tuple[str, str]
CATEGORIES = ("frame", "system", "pass", "gpu")  # report order
MIN_TEST_FRAMES = 8  # fewer frames per run: shown, never flagged


@dataclass(frozen=True, slots=True)
class SpanChange:
    """One span in both runs: medians, p95s and means (ms), the change and its verdict."""

    key: Key
    a: tuple[float, float, float] | None  # (median, p95, mean); None: not in run A
    b: tuple[float, float, float] | None
    ratio: float  # mean B / mean A (nan when either is missing or 0)
    p: float  # Holm-adjusted p-value of the means' test (nan: not tested)
    median_ratio: float  # median B / median A
    p_median: float  # Holm-adjusted p-value of the typical frames' test (sign or Mann-Whitney)
    verdict: str  # "slower", "faster", "only in A", "only in B" or ""


def per_frame_samples(prof: Profiler, warmup: int = 0) -> dict[Key, np.ndarray]:
    """Milliseconds per frame for every span, frames in order, the first `warmup` dropped.

    Systems count only their own time (the passes they run are spans of their own); a span
    that ran twice in a frame counts both; one that did not run in a frame counts 0 there.
    """
    parts = prof.frame_breakdown()
    for s in prof.spans:
        if s.category in ("frame", "gpu"):
            row = parts.setdefault(s.frame, {})
            row[(s.category, s.name)] = row.get((s.category, s.name), 0.0) + s.duration_ns / 1e6
    frames = sorted(parts)[warmup:]
    keys = sorted({k for f in frames for k in parts[f]})
    return {k: np.array([parts[f].get(k, 0.0) for f in frames]) for k in keys}


def _boot_log_means(samples: list[np.ndarray], block: int, starts: np.ndarray) -> np.ndarray:
    """log of each series' mean in circular block bootstrap resamples: (S, R).

    `starts` (R, k) are the first frames of the `k` blocks of each resample.
    """
    x = np.stack(samples)  # (S, n): the spans of one run share their frames
    n = x.shape[1]
    k = starts.shape[1]
    wrapped = np.concatenate([x, x[:, : block - 1]], axis=1)
    csum = np.concatenate([np.zeros((x.shape[0], 1)), np.cumsum(wrapped, axis=1)], axis=1)
    block_sums = csum[:, block:block + n] - csum[:, :n]  # (S, n): sum of the block at each start
    means = np.stack([row[starts].sum(axis=1) for row in block_sums]) / (k * block)
    return np.log(np.maximum(means, 1e-9))


def _ranks(x: np.ndarray) -> np.ndarray:
    """Ranks from 1, ties sharing their average rank."""
    _, inverse, counts = np.unique(x, return_inverse=True, return_counts=True)
    last = np.cumsum(counts)
    return (last - (counts - 1) / 2.0)[inverse]


def _typical_test(a: np.ndarray, b: np.ndarray) -> float:
    """Two-sided p-value that B's typical frame differs from A's (normal approximations).

    Runs of the same length are paired frame by frame, a sign test: in how many frames B
    took longer than A. Pairing cancels what differs between the frames of one scene
    script (views, cached work); counting signs, not sizes, lets a burst of load in one run
    weigh no more than any other frame. Runs of different lengths get a Mann-Whitney test.
    """
    if len(a) == len(b):
        d = b - a
        n = int(np.count_nonzero(d))
        if n == 0:
            return 1.0
        z = (2 * int(np.count_nonzero(d > 0)) - n) / math.sqrt(n)
    else:
        n_a, n_b = len(a), len(b)
        r = _ranks(np.concatenate([a, b]))
        u = r[n_a:].sum() - n_b * (n_b + 1) / 2
        _, counts = np.unique(np.concatenate([a, b]), return_counts=True)
        n = n_a + n_b
        var = n_a * n_b / 12 * ((n + 1) - (counts ** 3 - counts).sum() / (n * (n - 1)))
        z = (u - n_a * n_b / 2) / math.sqrt(var) if var > 0 else 0.0
    return math.erfc(abs(z) / math.sqrt(2))


def _holm(p: list[float]) -> list[float]:
    """Holm's step-down adjustment of p-values (controls the family-wise error rate)."""
    order = sorted(range(len(p)), key=lambda i: p[i])
    out = [1.0] * len(p)
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (len(p) - rank) * p[i]))
        out[i] = running
    return out


def compare_profiles(a: Profiler, b: Profiler, warmup: int = 2, alpha: float = 0.01,
                     min_change: float = 0.10, min_ms: float = 0.05, block: int = 8,
                     resamples: int = 2000, seed: int = 0) -> list[SpanChange]:
    """Every span of either run with its statistics and verdict (see the module docstring)."""
    sa, sb = per_frame_samples(a, warmup), per_frame_samples(b, warmup)
    keys = sorted(set(sa) | set(sb), key=lambda k: (CATEGORIES.index(k[0])
                                                     if k[0] in CATEGORIES else 9, k[1]))
    both = [k for k in keys if k in sa and k in sb
            and sa[k].mean() > 0 and sb[k].mean() > 0]
    n_a = len(next(iter(sa.values()))) if sa else 0
    n_b = len(next(iter(sb.values()))) if sb else 0
    raw: dict[tuple[Key, str], float] = {}  # (span, "mean" or "median") -> p
    if both and min(n_a, n_b) >= MIN_TEST_FRAMES:
        rng = np.random.default_rng(seed)  # the same folders always give the same report
        block = max(1, min(block, n_a, n_b))
        # long runs: fewer resamples (a standard error needs a few hundred), bounded memory
        resamples = max(200, min(resamples, 4_000_000 // math.ceil(max(n_a, n_b) / block)))
        starts_a = rng.integers(0, n_a, size=(resamples, math.ceil(n_a / block)))
        # Runs of the same frames (one scene script) resample the same frames from both, so
        # what differs between frames (views, cached work) cancels; otherwise independently.
        starts_b = starts_a if n_a == n_b else rng.integers(
            0, n_b, size=(resamples, math.ceil(n_b / block)))
        la = _boot_log_means([sa[k] for k in both], block, starts_a)
        lb = _boot_log_means([sb[k] for k in both], block, starts_b)
        for i, k in enumerate(both):
            diff = math.log(sb[k].mean() / sa[k].mean())
            se = float(np.std(lb[i] - la[i]))
            raw[(k, "mean")] = (0.0 if diff != 0 else 1.0) if se == 0 else math.erfc(
                abs(diff) / se / math.sqrt(2))
            raw[(k, "median")] = _typical_test(sa[k], sb[k])
    tested = list(raw)
    adj = dict(zip(tested, _holm([raw[t] for t in tested]), strict=True))

    def stats(x: np.ndarray | None) -> tuple[float, float, float] | None:
        if x is None or x.size == 0:
            return None
        return float(np.median(x)), float(np.percentile(x, 95)), float(x.mean())

    out = []
    for k in keys:
        xa, xb = stats(sa.get(k)), stats(sb.get(k))
        ratio = xb[2] / xa[2] if xa and xb and xa[2] > 0 else math.nan
        med_ratio = xb[0] / xa[0] if xa and xb and xa[0] > 0 else math.nan
        p, p_med = adj.get((k, "mean"), math.nan), adj.get((k, "median"), math.nan)
        verdict = ""
        if xa is None or xb is None:
            verdict = "only in B" if xa is None else "only in A"
        else:
            for q, r, i in ((p, ratio, 2), (p_med, med_ratio, 0)):  # the mean's verdict first
                if q < alpha and abs(r - 1.0) >= min_change and abs(xb[i] - xa[i]) >= min_ms:
                    verdict = "slower" if r > 1 else "faster"
                    break
        out.append(SpanChange(k, xa, xb, ratio, p, med_ratio, p_med, verdict))
    return out


def compare_report(changes: list[SpanChange], label_a: str, label_b: str,
                   notes: tuple[str, ...] = ()) -> str:
    """The comparison as a text table: per span both runs' median and p95, the ratios, p."""

    def cell(v: tuple[float, float, float] | None, i: int) -> str:
        return f"{v[i]:9.3f}" if v else f"{'-':>9}"

    def num(x: float) -> str:
        return "-" if math.isnan(x) else f"{x:.2f}"

    def prob(x: float) -> str:
        return "-" if math.isnan(x) else (f"{x:.3f}" if x >= 0.001 else "<0.001")

    lines = [f"A: {label_a}", f"B: {label_b}", *notes,
             f"{'category':8} {'name':28} {'A median':>9} {'A p95':>9} {'B median':>9} "
             f"{'B p95':>9} {'median':>7} {'p':>7} {'mean':>7} {'p':>7}  change",
             f"{'':8} {'':28} {'ms':>9} {'ms':>9} {'ms':>9} {'ms':>9} {'B/A':>7} {'':>7} "
             f"{'B/A':>7}"]
    for c in changes:
        lines.append(f"{c.key[0]:8} {c.key[1]:28} {cell(c.a, 0)} {cell(c.a, 1)} {cell(c.b, 0)} "
                     f"{cell(c.b, 1)} {num(c.median_ratio):>7} {prob(c.p_median):>7} "
                     f"{num(c.ratio):>7} {prob(c.p):>7}  {c.verdict}".rstrip())
    flagged = [c for c in changes if c.verdict in ("slower", "faster")]
    lines.append(f"{len(flagged)} significant change(s)" if flagged else
                 "no significant change")
    alone = [c for c in changes if c.verdict.startswith("only")]
    if alone:
        lines.append(f"{len(alone)} span(s) in one run only")
    return "\n".join(lines) + "\n"


def compare_chart(a: Profiler, b: Profiler, changes: list[SpanChange], path: Path,
                  labels: tuple[str, str] = ("A", "B"), warmup: int = 2, width: int = 1400,
                  height: int = 420) -> None:
    """Both runs' stacked per-frame bars side by side, on one scale, in the same colours.

    The frames compared are drawn (not the `warmup` ones, whose compiles would set the
    scale). The legend marks flagged spans with '*' (system and pass CPU time and the fence
    waits, as in frames.png; a pass is marked when its GPU time changed too).
    """
    from PIL import Image, ImageDraw

    def compared(prof: Profiler) -> dict[int, dict[Key, float]]:
        per = prof.frame_breakdown()
        return {f: per[f] for f in sorted(per)[warmup:]}

    pa, pb = compared(a), compared(b)
    names = sorted({k for per in (pa, pb) for parts in per.values() for k in parts})
    colours = span_colours(names)
    top = max((sum(parts.values()) for per in (pa, pb) for parts in per.values()),
              default=0.0) or 1.0
    legend_w, half = 260, width // 2
    height = max(height, 20 + 14 * len(names))  # room for every legend line
    img = Image.new("RGB", (width + legend_w, height), (255, 255, 255))
    draw = ImageDraw.Draw(img)
    draw_frame_bars(draw, pa, names, colours, top, (0, 0, half - 10, height), f"A: {labels[0]}")
    draw_frame_bars(draw, pb, names, colours, top, (half, 0, width, height), f"B: {labels[1]}")
    flagged = {c.key for c in changes if c.verdict in ("slower", "faster")}
    flagged |= {("pass", name) for cat, name in flagged if cat == "gpu"}  # a pass's GPU time
    draw_legend(draw, [f"{'*' if k in flagged else ' '}{k[0]}:{k[1]}" for k in names],
                [colours[k] for k in names], (width, 0), height)
    img.save(path)
