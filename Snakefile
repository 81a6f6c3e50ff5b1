# sphstudy: the study of Szewc (2010) as a pipeline. `snakemake --cores 2`.
import os
import sys

from snakemake.utils import validate

configfile: os.path.join(workflow.basedir, "config.yaml")
SCHEMA = os.path.join(workflow.basedir, "workflow", "schemas", "config.schema.yaml")


def _config_error(message):
    """Stop before any job with one line naming the key."""
    sys.stderr.write(f"sphstudy config error: {message}\n")
    sys.exit(1)


from sphstudy.config import schema_error, semantic_error

try:
    validate(config, SCHEMA)
    _problem = semantic_error(config)
except Exception:  # snakemake's message dumps the whole config: name the key instead
    _problem = schema_error(config, SCHEMA) or "does not match the schema"
if _problem:
    _config_error(_problem)

RESULTS = config["results"]

include: "workflow/rules/simulate.smk"
include: "workflow/rules/reference.smk"
include: "workflow/rules/analyse.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/campaigns.smk"


rule all:
    input:  # the run files too: a deleted one is redone (snakemake/snakemake#1978)
        f"{RESULTS}/summary.csv",
        rules.figures.output,
        run_files(),
    default_target: True
