"""SPH water: SI parameters, the OpenCL solver with atomic and sorted grids, a NumPy
reference, the validation scenes (hydrostatic column, dam break, basin), benchmark,
GL hand-off and headless video."""

__all__ = ["params", "setup", "solver", "reference", "scenes", "runs", "bench", "handoff",
           "video"]
