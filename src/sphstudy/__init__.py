"""sphstudy: how SPH enforces incompressibility, after Szewc (2010).

Layers: ``core`` (kernel, equation of state, pair sums, cells, neighbour lists, ghosts,
lattice analyses), ``methods`` (one module per scheme, behind ``runner.loop.Method``),
``flows`` (the scenes, their measurements and reference solutions), ``runner`` (parameters,
time loop, recorder, checkpoints, guard, I/O, CLI) and ``study`` (campaigns, config
validation, tables, plots).
"""
from .provenance import __version__, source_digest

__all__ = ["run", "plan", "source_digest", "__version__"]


def __getattr__(name):
    """``run`` and ``plan``, imported when first asked for (``sphstudy.run``, ``from sphstudy
    import run``): importing the package stays light (no numba), so the command line's
    interrupt handler is in place before the heavy imports, and Ctrl-C during them is one
    line too. The compiled packages import ``numba_cache`` themselves."""
    if name in ("run", "plan"):
        from .runner import simulate
        return getattr(simulate, name)
    raise AttributeError(f"module 'sphstudy' has no attribute {name!r}")
