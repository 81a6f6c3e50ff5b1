# What the rules share: the config's validation, and the run files each target needs.
import sys

from snakemake.exceptions import WorkflowError
from snakemake.utils import validate

from sphstudy.study.campaigns import campaign_runs, run_file
from sphstudy.study.config import schema_error, semantic_error

SCHEMA = os.path.join(workflow.basedir, "workflow", "schemas", "config.schema.yaml")


def config_error(message):
    """Stop before any job with one line naming the key."""
    sys.stderr.write(f"sphstudy config error: {message}\n")
    sys.exit(1)


try:
    validate(config, SCHEMA)
except WorkflowError:  # snakemake's message dumps the whole config: name the key instead
    config_error(schema_error(config, SCHEMA) or "does not match the schema")
_problem = semantic_error(config)
if _problem:
    config_error(_problem)

RESULTS = config["results"]
REFERENCE = f"{RESULTS}/reference/cavity_fd.nc"
CAMPAIGNS = {c: campaign_runs(config, c) for c in config.get("campaigns") or {}}


def run_files():
    """The main study's runs: results/runs/{scene}/{method}_N{n}.nc."""
    s = config["sweep"]
    return expand(f"{RESULTS}/runs/{{scene}}/{{method}}_N{{n}}.nc", scene=s["scenes"],
                  method=s["methods"], n=s["n"])


def reference_files(scenes=()):
    """[the reference] where the study or ``scenes`` (a campaign's) have a cavity, else []:
    the summary, the figures and the campaign tables compare the cavity runs with it."""
    return [REFERENCE] if "cavity" in {*config["sweep"]["scenes"], *scenes} else []


def campaign_scenes(*campaigns):
    """The scenes of these campaigns' runs (none named: of every campaign's)."""
    return {run[0] for c in campaigns or CAMPAIGNS for run in CAMPAIGNS[c].values()}


def campaign_files(campaign):
    """A campaign's run files (a point equal to an earlier run reuses that run's file)."""
    return [run_file(config, campaign, name, run) for name, run in CAMPAIGNS[campaign].items()]
