"""sphstudy: WCSPH and ISPH on validated flows, after Szewc (2010)."""
import functools
import hashlib
import os
import shutil
import time
from pathlib import Path

import numba

__version__ = "0.1.0"


@functools.lru_cache
def source_digest():
    """The first 12 hex digits of the SHA-1 of the package's source files (names and
    contents): which code made a result (every output file records it as
    ``sphstudy_source``, every checkpoint too), finer than the version number. Read once,
    at import: the source this process runs, even if the files change under it."""
    digest = hashlib.sha1()
    for path in sorted(Path(__file__).parent.glob("*.py")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:12]


def _numba_cache_dir():
    """A numba cache directory keyed by the package's source: numba checks only the
    timestamp of the file that defines a cached function, so a function compiled against
    an older version of a callee in another module would keep running the old callee."""
    return str(Path(__file__).parent / "__pycache__" / f"numba-{source_digest()}")


def _prune_numba_caches(current, keep=2, age_s=86400.0):
    """Remove the cache directories of older source versions (~11 MB each), except the
    ``keep`` most recent and any used within ``age_s``: a job still running an older
    version may yet write to its own."""
    others = [d for d in Path(current).parent.glob("numba-*") if str(d) != current]
    others.sort(key=lambda d: d.stat().st_mtime, reverse=True)
    for d in others[keep:]:
        if time.time() - d.stat().st_mtime > age_s:
            shutil.rmtree(d, ignore_errors=True)


source_digest()
if "NUMBA_CACHE_DIR" not in os.environ:
    numba.config.CACHE_DIR = _numba_cache_dir()
    try:
        _prune_numba_caches(numba.config.CACHE_DIR)
    except OSError:     # a read-only or concurrently pruned install: leave it
        pass

from .run import run  # noqa: E402

__all__ = ["run", "source_digest", "__version__"]
