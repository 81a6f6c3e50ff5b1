"""``python -m sphstudy``: the command line (``sphstudy.runner.cli``)."""
from .runner.cli import main

main()
