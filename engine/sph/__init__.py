"""SPH water: SI parameters, the OpenCL solver with atomic and sorted grids, a NumPy
reference, and the validation scenes (hydrostatic column, dam break, basin)."""

__all__ = ["params", "setup", "solver", "reference", "scenes", "handoff"]
