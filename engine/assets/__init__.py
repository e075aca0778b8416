"""Asset loading: Wavefront OBJ/MTL models and image textures."""

__all__ = ["obj", "mtl", "images", "model"]
