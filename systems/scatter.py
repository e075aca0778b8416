"""The scatter system: one `VegetationBatch` entity per terrain chunk, made and dropped with it.

The work is `engine.scatter.scatter_chunk`; this system only finds chunks that
have no batch yet, and batches whose chunk is gone. Chunks come from chunk
sources: a component type and a function that yields the chunks of one such
component. By default `TerrainMesh` entities are cut into squares of
`CHUNK_CELLS` cells; `terrain_chunk` reads one streamed chunk entity (any
component with `block`, `origin`, `spacing`, `valid` and `data.height`,
`data.normal`, `data.material`, as the streaming system's `TerrainChunk`).
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any

import esper
import numpy as np

from engine.app import App
from engine.scatter import Instances, ScatterTable, scatter_chunk
from engine.schedule import Phase, System
from systems.terrain_mesh import TerrainMesh, grid_mesh

__all__ = ["VegetationBatch", "ScatterSystem", "CHUNK_CELLS", "mesh_chunks", "terrain_chunk",
           "ChunkSource"]

CHUNK_CELLS = 32


@dataclass(slots=True)
class VegetationBatch:
    """The instances of one chunk: model id, position, yaw, scale (one entity per chunk)."""

    chunk: tuple[int, ...]
    source: int  # entity of the terrain the chunk belongs to
    model: np.ndarray  # uint16 [n]
    position: np.ndarray  # float32 [n, 3]
    yaw: np.ndarray  # float32 [n]
    scale: np.ndarray  # float32 [n]
    gpu: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def of(cls, chunk: tuple[int, ...], source: int, inst: Instances) -> VegetationBatch:
        """Wrap a chunk's instance arrays."""
        return cls(chunk, source, inst.model, inst.position, inst.yaw, inst.scale)


Chunk = tuple[tuple[int, ...], tuple[float, float], float, np.ndarray, np.ndarray, np.ndarray]
ChunkSource = tuple[type, Callable[[Any], Iterable[Chunk]]]


def terrain_chunk(chunk: Any) -> Iterator[Chunk]:
    """The one chunk of a streamed block: its real (not padded) vertices.

    Blocks do not share their edge vertices, so the one-cell strip between two
    blocks belongs to neither and gets no plants.
    """
    cols, rows = chunk.valid
    d = chunk.data
    yield (tuple(chunk.block), tuple(chunk.origin), float(chunk.spacing), d.height[:rows, :cols],
           d.normal[:rows, :cols], d.material[:rows, :cols])


def mesh_chunks(mesh: TerrainMesh, cells: int = CHUNK_CELLS) -> Iterator[Chunk]:
    """Yield (chunk id, origin, spacing, height, normal, material) squares of a terrain mesh."""
    data = grid_mesh(mesh.heights, mesh.spacing, mesh.origin, mesh.normals,
                     mesh.materials)["vertices"]
    rows, cols = mesh.heights.shape
    verts = data.reshape(rows, cols, -1)
    for ci in range(0, rows - 1, cells):
        for cj in range(0, cols - 1, cells):
            sl = (slice(ci, min(ci + cells, rows - 1) + 1),
                  slice(cj, min(cj + cells, cols - 1) + 1))
            origin = (mesh.origin[0] + cj * mesh.spacing, mesh.origin[1] + ci * mesh.spacing)
            v = verts[sl]
            yield ((ci // cells, cj // cells), origin, mesh.spacing, v[..., 1], v[..., 3:6],
                   v[..., 9].astype(np.uint8))


class ScatterSystem(System):
    """Scatters vegetation over every terrain chunk once; drops batches of vanished chunks."""

    name = "scatter"
    phase = Phase.SIM
    reads: tuple[type, ...] = (TerrainMesh,)
    writes = (VegetationBatch,)

    def __init__(self, table: ScatterTable, after: tuple[str, ...] = (),
                 sources: list[ChunkSource] | None = None) -> None:
        self.table = table
        self.after = tuple(after)  # e.g. ("streaming",) when chunks stream in
        self.sources: list[ChunkSource] = sources or [(TerrainMesh, mesh_chunks)]
        self.reads = tuple(t for t, _ in self.sources)
        self.done: dict[int, list[int]] = {}  # terrain entity -> its batch entities

    def setup(self, app: App) -> None:
        """Draw the scatter seed from the world seed."""
        self.seed = int(app.rng("scatter").integers(0, 2**62))

    def run(self, app: App, dt: float) -> None:
        """Create batches for new chunks, delete those whose terrain is gone."""
        for src in [s for s in self.done if not esper.entity_exists(s)]:
            for e in self.done.pop(src):
                if esper.entity_exists(e):
                    esper.delete_entity(e, immediate=True)
        assert self.table is not None
        for kind, chunks_of in self.sources:
            comp: Any
            for ent, comp in esper.get_component(kind):
                if ent in self.done:
                    continue
                batches = []
                for chunk, origin, spacing, h, n, m in chunks_of(comp):
                    inst = scatter_chunk(self.seed, chunk, origin, spacing, h, n, m, self.table)
                    batches.append(esper.create_entity(VegetationBatch.of(chunk, ent, inst)))
                self.done[ent] = batches

    def state_hash(self, app: App) -> bytes | None:
        """Digest of every batch's instance arrays, in chunk order."""
        h = hashlib.blake2b(digest_size=16)
        for _, b in sorted(esper.get_component(VegetationBatch), key=lambda eb: eb[1].chunk):
            for arr in (b.model, b.position, b.yaw, b.scale):
                h.update(arr.tobytes())
        return h.digest()
