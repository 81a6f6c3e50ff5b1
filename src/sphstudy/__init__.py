"""sphstudy: how SPH enforces incompressibility, after Szewc (2010).

Layers: ``core`` (kernel, equation of state, pair sums, cells, neighbour lists, ghosts,
lattice analyses), ``methods`` (one module per scheme, behind ``runner.loop.Method``),
``flows`` (the scenes, their measurements and reference solutions), ``runner`` (parameters,
time loop, recorder, checkpoints, guard, I/O, CLI) and ``study`` (campaigns, config
validation, tables, plots).
"""
from . import numba_cache  # noqa: F401  (before any compiled module: see numba_cache)
from .provenance import __version__, source_digest
from .runner.simulate import plan, run

__all__ = ["run", "plan", "source_digest", "__version__"]
