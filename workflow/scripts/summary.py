"""Rule summary: one row per run file -> summary.csv (written atomically)."""
import sys

from sphstudy.runner.io import atomic
from sphstudy.study.tables import summary_table

sys.stderr = open(snakemake.log[0], "w")
with atomic(snakemake.output[0]) as tmp:
    summary_table(snakemake.input.runs, *snakemake.input.reference).to_csv(tmp, index=False)
