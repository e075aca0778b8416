"""World store and terrain streaming: blocks on disk, block cache, terrain API, TerrainView.

* `WorldStore` -- one SQLite file per world; compressed, checksummed, atomically written blocks.
* `Terrain` -- vertex get/set and region read/write over the store through an LRU `BlockCache`.
* `TerrainView` -- the k x k ring of blocks around the camera, loaded on a background thread.
* `tiled_gen` -- tile-by-tile world generation into a store (process pool or Dask).
"""

from .block import (
    ATTRIBUTES,
    BlockData,
    CorruptBlockError,
    OutOfWorldError,
    StoreFormatError,
    VertexArrays,
    filled_block,
)
from .cache import BlockCache
from .store import FORMAT_VERSION, StoreHeader, WorldStore
from .terrain import Terrain
from .terrain_view import TerrainView, ViewChanges

__all__ = [
    "ATTRIBUTES",
    "BlockData",
    "BlockCache",
    "CorruptBlockError",
    "FORMAT_VERSION",
    "OutOfWorldError",
    "StoreFormatError",
    "StoreHeader",
    "Terrain",
    "TerrainView",
    "VertexArrays",
    "ViewChanges",
    "WorldStore",
    "filled_block",
]
