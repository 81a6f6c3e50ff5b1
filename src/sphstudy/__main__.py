"""``python -m sphstudy``: the command line (``sphstudy.runner.cli``)."""
import sys

from .runner.cli import main

sys.exit(main())
