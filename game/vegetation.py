"""Which plant grows where: the demo's scatter table over the terrain materials."""

from __future__ import annotations

import esper

from engine.app import App
from engine.scatter import ScatterRule, ScatterTable
from engine.terrain.materials import Material
from systems.scatter import ChunkSource, ScatterSystem, terrain_chunk
from systems.sea import Sea
from systems.streaming import TerrainChunk
from systems.vegetation import VegetationSettings, VegetationSystem

__all__ = ["MODEL_NAMES", "model_id", "default_table", "vegetation", "VegetationSettings"]

# Model ids are positions in this list (instance arrays store the id).
MODEL_NAMES = ("palm", "broadleaf", "birch", "fir", "cactus", "bush", "mushroom", "flower",
               "stone")


def model_id(name: str) -> int:
    """The id of plant `name` in instance arrays."""
    return MODEL_NAMES.index(name)


def default_table(density_scale: float = 1.0) -> ScatterTable:
    """Per material: candidates per m² and weighted models, "nothing" included."""
    m = model_id
    d = density_scale
    rules = {
        Material.SAND: ScatterRule(0.004 * d, {m("palm"): 3, m("cactus"): 2, m("stone"): 0.5},
                                   nothing=4, max_slope_deg=20),
        Material.GRASS: ScatterRule(0.03 * d, {m("broadleaf"): 2, m("birch"): 1.5, m("bush"): 3,
                                               m("flower"): 4, m("mushroom"): 1},
                                    nothing=3, max_slope_deg=28),
        Material.EARTH: ScatterRule(0.02 * d, {m("fir"): 4, m("bush"): 2, m("mushroom"): 1,
                                               m("stone"): 0.5}, nothing=2, max_slope_deg=32),
        Material.LIGHT_ROCK: ScatterRule(0.006 * d, {m("fir"): 1, m("stone"): 3}, nothing=4,
                                         max_slope_deg=40),
        Material.DARK_ROCK: ScatterRule(0.004 * d, {m("stone"): 1}, nothing=3, max_slope_deg=45),
        Material.SNOW: ScatterRule(0.003 * d, {m("stone"): 1}, nothing=2, max_slope_deg=35),
    }
    scale = {m("palm"): (0.8, 1.2), m("broadleaf"): (0.8, 1.3), m("birch"): (0.8, 1.2),
             m("fir"): (0.7, 1.3), m("cactus"): (0.7, 1.1), m("bush"): (0.7, 1.3),
             m("mushroom"): (0.8, 1.6), m("flower"): (0.8, 1.4), m("stone"): (0.5, 2.0)}
    water = frozenset({int(Material.SEA_BED), int(Material.RIVER_BED), int(Material.LAKE_BED)})
    return ScatterTable(rules={int(k): v for k, v in rules.items()}, scale=scale,
                        water_materials=water)


def vegetation(app: App) -> None:
    """Feature: scatter plants over the terrain chunks and draw them (G-buffer and shadows)."""
    cfg = app.config
    app.settings.add(VegetationSettings)
    if not cfg.get("vegetation", True):
        return
    present = {s.name for s in app.systems}
    # after the terrain it scatters on (a system the scene lacks imposes nothing)
    after = ("sun", "streaming", "clipmap")
    table = default_table(cfg.number("vegetation_density", 1.0))
    seas = [sea.level for _, sea in esper.get_component(Sea)]
    if seas:  # nothing grows under the sea surface, whatever the material there
        table.water_level = max(seas)
    sources: list[ChunkSource] | None = None
    if "streaming" in present:  # streamed worlds: one batch per streamed chunk entity
        sources = [(TerrainChunk, terrain_chunk)]
    app.add_system(ScatterSystem(table, after=after, sources=sources))
    draw = VegetationSystem(MODEL_NAMES)
    app.add_system(draw)
    draw.declare(app)
