# sphstudy: the study of Szewc (2010) as a pipeline. `snakemake --cores 2`.
import os
import sys

from sphstudy.study.config import yaml_error

# a YAML syntax error as one line with its line number (Snakemake's message has none)
_yaml_problem = yaml_error(os.path.join(workflow.basedir, "config.yaml"))
if _yaml_problem:
    sys.stderr.write(f"sphstudy config error: {_yaml_problem}\n")
    sys.exit(1)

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
