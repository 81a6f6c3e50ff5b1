"""The schemes, one module each, behind ``runner.loop.Method``; ``METHODS`` is the registry
``--method`` chooses from. Adding a scheme: its module, one ``register`` line below, its
parameters in ``runner.params.PARAMETERS``."""
from .. import numba_cache  # noqa: F401  (before any compiled function: see numba_cache)
from .edac import EDAC
from .iisph import IISPH
from .isph import ISPH
from .isph_pps import ISPHParticles
from .tvf import TVF
from .wcsph import WCSPH

METHODS = {}


def register(name, method):
    """Make ``method`` (a ``runner.loop.Method``) the scheme ``--method name`` runs."""
    if not name.replace("_", "").isalnum():
        raise ValueError(f"a method name is letters, digits and _, got {name!r}")
    method.name = name
    METHODS[name] = method
    return method


register("wcsph", WCSPH())
register("isph", ISPH())
register("edac", EDAC())
register("tvf", TVF())
register("isph_pps", ISPHParticles())
register("iisph", IISPH())
