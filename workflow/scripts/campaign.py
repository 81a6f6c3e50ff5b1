"""Rule of one campaign (config `campaigns:`): its table (CSV, atomically) and figure."""
import sys

import pandas as pd
import matplotlib
import xarray as xr

from sphstudy.runner.io import atomic
from sphstudy.study.tables import campaign_table
from sphstudy.study import plots

matplotlib.use("Agg")      # files only: no display

sys.stderr = open(snakemake.log[0], "w")
df = campaign_table(snakemake.input.runs, snakemake.params.names, *snakemake.input.reference,
                    root=snakemake.config["results"])
with atomic(snakemake.output.table) as tmp:
    df.to_csv(tmp, index=False)
runs = {name: xr.load_dataset(p) for name, p in zip(snakemake.params.names,
                                                   snakemake.input.runs)}
# the variants figure: PySPH's Ghia errors (benchmarks/peer_pysph.py), where measured
extra = {"peer": pd.read_csv(snakemake.input.peer[0])} if snakemake.input.peer else {}
if snakemake.params.campaign == "flow" and snakemake.input.reference:   # beside the runs
    extra["reference"] = xr.load_dataset(snakemake.input.reference[0])
fig = plots.CAMPAIGN_PLOTS[snakemake.params.campaign](df, runs, **extra)
with atomic(snakemake.output.figure) as tmp:
    fig.savefig(tmp, dpi=110)
