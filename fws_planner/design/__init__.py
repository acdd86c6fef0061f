"""Design studies: non-dimensional design keys, body-space measures, parameter sweeps."""
