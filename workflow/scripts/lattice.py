"""Rule lattice: the linear analyses of the lattice pair sums -> lattice.csv (atomically)."""
import sys

from sphstudy.runner.io import atomic
from sphstudy.study.tables import lattice_table

sys.stderr = open(snakemake.log[0], "w")
with atomic(snakemake.output[0]) as tmp:
    lattice_table().to_csv(tmp, index=False)
