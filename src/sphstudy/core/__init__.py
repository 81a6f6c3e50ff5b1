"""The numerical core: kernel, equation of state, pair sums, cells, neighbour lists, ghosts
and the lattice analyses; compiled, and free of any notion of a run."""
from .. import numba_cache  # noqa: F401  (before any compiled function: see numba_cache)
