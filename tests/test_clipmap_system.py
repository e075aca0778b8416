"""The clipmap update system without GL: placement per tick, planned uploads, replay hash."""

from __future__ import annotations

import esper
import numpy as np

from engine.app import App
from engine.components import Camera
from engine.terrain.clipmap import ArrayHeightSource, ClipmapConfig
from game.scene import core
from systems.clipmap import Clipmap, clipmap


def test_sim_places_levels_under_the_camera_and_plans_uploads() -> None:
    z, x = np.mgrid[0:65, 0:65].astype(np.float32)
    src = ArrayHeightSource(np.sin(x / 5) * np.cos(z / 4) * 10, spacing=2.0, origin=(-64.0, -64.0))
    app = App(gl=None)
    app.use(core)
    clip = clipmap(app, src, ClipmapConfig(15, 3))
    esper.create_entity(Camera(position=(10.0, 30.0, -6.0)))
    app.run_ticks(1)
    assert isinstance(esper.get_component(Clipmap)[0][1], Clipmap)
    centre = clip.placement.centre(clip.config, 0) * src.spacing + np.array(src.origin)
    assert np.all(np.abs(centre - (10.0, -6.0)) <= src.spacing)  # within one grid step
    assert [sum(u.texels for u in plan) for plan in clip.pending] == [16 * 16] * 3
    first = app.state_hashes()["clipmap"]
    esper.get_component(Camera)[0][1].position = (50.0, 30.0, -6.0)
    app.run_ticks(1)
    assert app.state_hashes()["clipmap"] != first
    app.close()


def test_invalidate_plans_full_uploads() -> None:
    from systems.clipmap import invalidate

    src = ArrayHeightSource(np.zeros((33, 33), np.float32))
    app = App(gl=None)
    app.use(core)
    clip = clipmap(app, src, ClipmapConfig(15, 2))
    esper.create_entity(Camera(position=(3.0, 30.0, 3.0)))
    app.run_ticks(1)
    clip.uploaded = [tuple(int(v) >> lvl for v in clip.placement.origins[lvl]) for lvl in range(2)]
    app.run_ticks(1)
    assert clip.pending == [[], []]
    invalidate(clip)
    assert [sum(u.texels for u in p) for p in clip.pending] == [256, 256]
    app.close()
