"""The package's numba settings: the cache folder, keyed by the source (its one import side
effect beside a warning filter), and the pipeline of cached callers of parallel functions.

numba checks only the timestamp of the file that defines a cached function, so a function
compiled against an older version of a callee in another module would keep running the old
callee. Each source digest therefore gets its own folder; the folders of older sources are
pruned. Imported before any compiled function by the packages and modules that have them
(``core``, ``methods``, ``runner.guard``, ``runner.timers``): numba fixes a function's cache
folder when it is decorated. Not by ``sphstudy/__init__.py``, which stays light (it would
import numba before the command line can handle an interrupt).
"""
import os
import shutil
import time
import warnings
from pathlib import Path

import numba
from numba.core.cpu import ParallelOptions
from numba.core.errors import NumbaPerformanceWarning

from .provenance import PACKAGE, source_digest


# numba's parallel pipeline with every loop transformation off, for a cached function that
# calls a parallel one: compiled by the serial pipeline against a parallel callee loaded
# from the cache, such a caller's cached code segfaults when loaded (numba issues #4807 and
# #8578, open; reproduced here with ``lists.rebuild``), compiled by this one it does not.
# Nothing in the caller is parallelised, so its arithmetic and its order are unchanged. An
# options object, not a dict: numba pops a dict's keys at the first compile, and the empty
# dict left would turn every transformation on for the next.
CALLS_PARALLEL = ParallelOptions({k: False for k in (
    "comprehension", "prange", "numpy", "reduction", "setitem", "stencil", "fusion",
    "inplace_binop")})
# ... of which numba warns, at each compile, that it found nothing to parallelise
warnings.filterwarnings("ignore", r"\s*The keyword argument 'parallel=True' was specified "
                        "but no transformation", NumbaPerformanceWarning)


def cache_dir():
    """The numba cache folder of this source: ``__pycache__/numba-<digest>`` in the package."""
    return str(PACKAGE / "__pycache__" / f"numba-{source_digest()}")


def prune(current, keep=2, age_s=86400.0):
    """Remove the cache folders of older sources (~11 MB each), except the ``keep`` most
    recent and any used within ``age_s``: a job still running an older version may yet
    write to its own."""
    others = [d for d in Path(current).parent.glob("numba-*") if str(d) != current]
    others.sort(key=lambda d: d.stat().st_mtime, reverse=True)
    for d in others[keep:]:
        if time.time() - d.stat().st_mtime > age_s:
            shutil.rmtree(d, ignore_errors=True)


def configure():
    """Point numba at this source's cache folder (unless NUMBA_CACHE_DIR is set) and prune."""
    if "NUMBA_CACHE_DIR" in os.environ:
        return
    numba.config.CACHE_DIR = cache_dir()
    try:
        prune(numba.config.CACHE_DIR)
    except OSError:     # a read-only or concurrently pruned install: leave it
        pass


configure()
