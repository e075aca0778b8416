"""GPU boundaries: GL contexts (window or headless EGL), OpenCL contexts, frame graph."""

__all__ = ["cl", "context"]
