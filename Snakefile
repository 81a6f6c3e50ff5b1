# sphstudy: the study of Szewc (2010) as a pipeline. `snakemake --cores 2`.
import math
import os
import sys

from snakemake.utils import validate

configfile: os.path.join(workflow.basedir, "config.yaml")
SCHEMA = os.path.join(workflow.basedir, "workflow", "schemas", "config.schema.yaml")


def _config_error(message):
    """Stop before any job with one line naming the key."""
    sys.stderr.write(f"sphstudy config error: {message}\n")
    sys.exit(1)


try:
    validate(config, SCHEMA)
except Exception:
    import jsonschema
    import yaml
    with open(SCHEMA) as fh:
        err = jsonschema.exceptions.best_match(
            jsonschema.Draft202012Validator(yaml.safe_load(fh)).iter_errors(config))
    where = ".".join(str(p) for p in err.absolute_path) or "(top level)"
    _config_error(f"{where}: {err.message}")


def _check_config(cfg):
    """What a JSON schema cannot say; one message naming the key."""
    from sphstudy.run import DEFAULTS, ParameterError, convert
    for n in cfg["sweep"]["n"]:
        if math.isqrt(n) ** 2 != n:
            _config_error(f"sweep.n: {n} is not a perfect square")
    for scene in cfg["sweep"]["scenes"]:
        if scene not in cfg["scenes"]:
            _config_error(f"scenes.{scene}: missing (t_end, t_out)")
        times = cfg["scenes"][scene]
        late = [t for t in times["t_out"] if t > times["t_end"]]
        if late:
            _config_error(f"scenes.{scene}.t_out: {late} beyond t_end = {times['t_end']}")
    for group, values in cfg["params"].items():
        for key, value in (values or {}).items():
            if key in ("t_end", "t_out", "dt", "dt_mode", "threads", "poisson_solver"):
                _config_error(f"params.{group}.{key}: set it at the top level")
            try:
                convert(key, value)
            except ParameterError as err:
                _config_error(f"params.{group}.{key}: {err}")


_check_config(config)
RESULTS = config["results"]

include: "workflow/rules/simulate.smk"
include: "workflow/rules/analyse.smk"
include: "workflow/rules/figures.smk"


rule all:
    input:
        f"{RESULTS}/summary.csv",
        rules.figures.output,
    default_target: True
