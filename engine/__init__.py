"""terra engine: ECS schedule, frame graph, GPU contexts, terrain, assets.

The engine holds no game content; `game/` builds the demo on top of it.
"""

__all__ = ["paths", "errors"]
