"""Rule summary: one row per run file -> summary.csv (written atomically)."""
import os
import sys

from sphstudy.study import summary_table

sys.stderr = open(snakemake.log[0], "w")
out = snakemake.output[0]
tmp = out + ".tmp"
summary_table(snakemake.input.runs, *snakemake.input.reference).to_csv(tmp, index=False)
os.replace(tmp, out)
