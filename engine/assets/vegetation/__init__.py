"""Procedural low-poly plant building blocks: mesh builder, shapes, textures."""

__all__ = ["mesh", "shapes", "textures"]
