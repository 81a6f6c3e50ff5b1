"""Rule summary: one row per run file -> summary.csv, one row per run and output time ->
series.csv (both written atomically)."""
import sys

from sphstudy.runner.io import atomic
from sphstudy.study.tables import series_table, summary_table

sys.stderr = open(snakemake.log[0], "w")
with atomic(snakemake.output.summary) as tmp:
    summary_table(snakemake.input.runs, *snakemake.input.reference,
                  root=snakemake.config["results"]).to_csv(tmp, index=False)
with atomic(snakemake.output.series) as tmp:
    series_table(snakemake.input.runs, *snakemake.input.reference).to_csv(tmp, index=False)
