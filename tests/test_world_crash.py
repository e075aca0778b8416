"""A writer killed with SIGKILL mid-write leaves a store whose blocks are all old or new."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from engine.paths import ROOT
from engine.world import WorldStore, filled_block

N, NB = 128, 4

# Rewrites every block forever: generation g fills heights with g + block id, material g % 9.
# Blocks are written in batches of 1..3 (one transaction each), so a batch is all-or-nothing.
# (9 materials: a store refuses ids outside the material table.)
WRITER = f"""
import sys
from engine.world import WorldStore, filled_block
s = WorldStore.open(sys.argv[1])
ids = [(bx, bz) for bz in range({NB}) for bx in range({NB})]
g = 1
print("started", flush=True)
while True:
    i = 0
    while i < len(ids):
        k = 1 + (g + i) % 3
        s.write_blocks([filled_block(bx, bz, {N}, g + bz * {NB} + bx, g % 9)
                        for bx, bz in ids[i:i + k]])
        i += k
    g += 1
"""


def _generation(block) -> int:
    """The single generation a block holds; fails if its vertices disagree."""
    bid = block.bz * NB + block.bx
    g = block.height - bid
    assert np.all(g == g[0, 0]), f"block {block.id} mixes generations"
    assert np.all(block.material == int(g[0, 0]) % 9), f"block {block.id} material torn"
    np.testing.assert_allclose(block.normal[..., 1], 1.0)
    return int(g[0, 0])


@pytest.mark.slow
@pytest.mark.parametrize("trial", range(3))
def test_sigkill_mid_write_leaves_every_block_old_or_new(tmp_path, trial):
    path = tmp_path / "w.terra"
    with WorldStore.create(path, size=N * NB, block_size=N, codec="f32") as s:
        s.write_blocks([filled_block(bx, bz, N, bz * NB + bx, 0)
                        for bz in range(NB) for bx in range(NB)])
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-c", WRITER, str(path)], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        assert proc.stdout.readline().strip() == b"started", proc.stderr.read()
        end = time.monotonic() + random.Random(trial).uniform(0.2, 0.8)
        reads = 0
        with WorldStore.open(path, readonly=True) as reader:  # reads on while the writer writes
            while time.monotonic() < end:
                _generation(reader.read_block(reads % NB, (reads // NB) % NB))
                reads += 1
        assert reads > 0
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    with WorldStore.open(path) as s:
        assert s.verify() == []
        assert s.block_ids() == {(bx, bz) for bx in range(NB) for bz in range(NB)}
        gens = [_generation(s.read_block(bx, bz)) for bz in range(NB) for bx in range(NB)]
    # blocks are rewritten in order, so generations never increase along the write order
    assert all(a >= b for a, b in zip(gens, gens[1:], strict=False)), gens
    assert gens[0] - gens[-1] <= 1
    assert max(gens) >= 1, "the writer never committed anything before the kill"
    if gens[0] != gens[-1]:  # killed mid-pass: the split must fall between two batches
        g, split = gens[0], gens.index(gens[-1])
        assert split in _batch_starts(g, NB * NB), (split, gens)


def _batch_starts(g: int, count: int) -> set[int]:
    """Indices where the writer's transactions start in pass g (mirrors WRITER)."""
    starts, i = set(), 0
    while i < count:
        starts.add(i)
        i += 1 + (g + i) % 3
    return starts
