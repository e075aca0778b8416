"""SPH water: SI parameters, the OpenCL solver (WCSPH and DFSPH, atomic and sorted grids),
a NumPy reference, the boundary volume map, the validation scenes (hydrostatic column, dam
break, basin), the demo river's water configuration, benchmark, plot, GL hand-off and
headless video."""

__all__ = ["params", "setup", "solver", "dfsph", "boundary", "reference", "scenes", "runs",
           "bench", "demo", "plot", "handoff", "video"]
