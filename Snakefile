# sphstudy: the study of Szewc (2010) as a pipeline. `snakemake --cores 2`.
import os

configfile: os.path.join(workflow.basedir, "config.yaml")
report: "workflow/report/workflow.rst"

include: "workflow/rules/common.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/reference.smk"
include: "workflow/rules/analyse.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/campaigns.smk"
include: "workflow/rules/findings.smk"


rule all:
    input:  # the run files too: a deleted one is redone (snakemake/snakemake#1978)
        f"{RESULTS}/summary.csv",
        f"{RESULTS}/series.csv",
        f"{RESULTS}/lattice.csv",
        FIGURE_FILES,
        run_files(),
    default_target: True
