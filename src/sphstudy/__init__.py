"""sphstudy: WCSPH and ISPH on validated flows, after Szewc (2010)."""
__version__ = "0.1.0"

from .run import run  # noqa: E402

__all__ = ["run", "__version__"]
