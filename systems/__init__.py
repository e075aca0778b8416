"""Engine systems, one module each (streaming, clipmap, scatter, sph, shadow, ...)."""
