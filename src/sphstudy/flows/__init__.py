"""The flows: the scenes (geometry, walls, defaults), what is measured on them and their
reference solutions (exact series, Ghia et al. 1982, the finite-difference cavity)."""
