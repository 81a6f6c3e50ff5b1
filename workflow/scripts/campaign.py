"""Rule of one campaign (config `campaigns:`): its table (CSV, atomically) and figure."""
import os
import sys

import xarray as xr

from sphstudy import plots
from sphstudy.study import campaign_table

sys.stderr = open(snakemake.log[0], "w")
df = campaign_table(snakemake.input.runs, snakemake.params.names, *snakemake.input.reference)
tmp = snakemake.output.table + ".tmp"
df.to_csv(tmp, index=False)
os.replace(tmp, snakemake.output.table)
runs = {name: xr.load_dataset(p) for name, p in zip(snakemake.params.names,
                                                   snakemake.input.runs)}
fig = plots.CAMPAIGN_PLOTS[snakemake.params.campaign](df, runs)
tmp = snakemake.output.figure + ".tmp.png"
fig.savefig(tmp, dpi=110)
os.replace(tmp, snakemake.output.figure)
