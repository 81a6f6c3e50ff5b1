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
from numba.core import event

from .. import numba_cache  # noqa: F401  (before any compiled function: see numba_cache)

NEIGHBOURS, INTERACTIONS, POISSON, OTHER = 0, 1, 2, 3
NAMES = ("cpu_neighbours_s", "cpu_interactions_s", "cpu_poisson_s", "cpu_other_s")
EVERY = 32


class _Stop:
    """What ``now`` raises, if anything: set by the run's signal handler."""
    exception = None


STOP = _Stop()


class _CompileClock(event.Listener):
    """The CPU seconds this process has spent in numba compiling (the outermost
    "numba:compile" events: a cache miss; loading from the cache is not one). A first run
    of new code compiles for 30 to 90 s inside its first step; the run's times leave that
    out (``COMPILE.cpu`` read before and after) and record it as ``compile_cpu_s``."""

    def __init__(self):
        self.cpu, self._depth, self._t0 = 0.0, 0, 0.0

    def on_start(self, ev):
        if self._depth == 0:
            self._t0 = time.process_time()
        self._depth += 1

    def on_end(self, ev):
        self._depth -= 1
        if self._depth == 0:
            self.cpu += time.process_time() - self._t0


COMPILE = _CompileClock()
event.register("numba:compile", COMPILE)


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
