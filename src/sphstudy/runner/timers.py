"""Phase timers for the compiled step loops, sampled to stay off the hot path.

Every ``EVERY``-th step is timed phase by phase (a call back into Python costs ~1 us); the
sampled fractions then split the loop's measured CPU time. Phases: NEIGHBOURS (sort, ghost
list, neighbour lists), INTERACTIONS (ghost refresh and particle/grid sums), POISSON (grid
solve), OTHER (integration, equation of state, guard).

The sampled clock is also the one place a compiled loop runs Python, so it is where a
signal handler runs during a loop: ``now`` raises ``STOP.exception`` there when
``runner.simulate`` has asked for a stop anywhere (an exception raised by the handler itself
at that point came out as numba's SystemError, not as the interrupt).
"""
import time

import numba
import numpy as np

from .. import numba_cache  # noqa: F401  (before any compiled function: see numba_cache)

NEIGHBOURS, INTERACTIONS, POISSON, OTHER = 0, 1, 2, 3
NAMES = ("cpu_neighbours_s", "cpu_interactions_s", "cpu_poisson_s", "cpu_other_s")
EVERY = 32


class _Stop:
    """What ``now`` raises, if anything: set by the run's signal handler."""
    exception = None


STOP = _Stop()


def now():
    """perf_counter(), or STOP.exception raised from inside the compiled loop's callback."""
    t = time.perf_counter()
    if STOP.exception is not None:
        raise STOP.exception
    return t


@numba.njit(cache=True)
def clock(on):
    """perf_counter() when this step is sampled, else 0 (no call into Python)."""
    t = 0.0
    if on:
        with numba.objmode(t="float64"):
            t = now()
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
