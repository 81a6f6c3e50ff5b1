"""Phase timers for the compiled step loops, sampled to stay off the hot path.

Every ``EVERY``-th step is timed phase by phase (a call back into Python costs ~1 us); the
sampled fractions then split the loop's measured CPU time. Phases: NEIGHBOURS (sort, ghost
list, neighbour lists), INTERACTIONS (ghost refresh and particle/grid sums), POISSON (grid
solve), OTHER (integration, equation of state, guard).
"""
import time

import numba
import numpy as np

NEIGHBOURS, INTERACTIONS, POISSON, OTHER = 0, 1, 2, 3
NAMES = ("cpu_neighbours_s", "cpu_interactions_s", "cpu_poisson_s", "cpu_other_s")
EVERY = 32


@numba.njit(cache=True)
def clock(on):
    """perf_counter() when this step is sampled, else 0 (no call into Python)."""
    t = 0.0
    if on:
        with numba.objmode(t="float64"):
            t = time.perf_counter()
    return t


@numba.njit(cache=True)
def lap(on, acc, phase, t0):
    """Add the time since t0 to acc[phase]; return the new start time."""
    if not on:
        return 0.0
    t = clock(True)
    acc[phase] += t - t0
    return t


def split(acc, cpu_total, methods_phases):
    """Distribute cpu_total over the phases in proportion to the sampled times."""
    total = float(np.sum(acc))
    out = {}
    for k in methods_phases:
        out[NAMES[k]] = cpu_total * float(acc[k]) / total if total > 0 else 0.0
    return out
