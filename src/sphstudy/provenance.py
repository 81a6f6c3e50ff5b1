"""What every output file records of the code that made it: the version, the digest of the
package's source, and the versions of the libraries that compute."""
import functools
import hashlib
import platform
from pathlib import Path

__version__ = "0.1.0"
PACKAGE = Path(__file__).parent


@functools.lru_cache
def source_digest():
    """The first 12 hex digits of the SHA-1 of the package's source files (paths relative to
    the package, and contents): which code made a result (every output file records it as
    ``sphstudy_source``, every checkpoint too), finer than the version number. Read once per
    process: the source this process runs, even if the files change under it."""
    digest = hashlib.sha1()
    for path in sorted(PACKAGE.rglob("*.py")):
        digest.update(path.relative_to(PACKAGE).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:12]


def versions():
    """sphstudy's version and source digest, NumPy, SciPy, numba and Python."""
    import numba
    import numpy as np
    import scipy
    return {"sphstudy_version": __version__, "sphstudy_source": source_digest(),
            "numpy_version": np.__version__, "scipy_version": scipy.__version__,
            "numba_version": numba.__version__, "python_version": platform.python_version()}
