# sphstudy: the study of Szewc (2010) as a pipeline. `snakemake --cores 2`.
import math
import os

from snakemake.utils import validate

configfile: os.path.join(workflow.basedir, "config.yaml")
validate(config, os.path.join(workflow.basedir, "workflow", "schemas", "config.schema.yaml"))


def _check_config(cfg):
    """What a JSON schema cannot say; one message naming the key."""
    from sphstudy.run import DEFAULTS, ParameterError, convert
    for n in cfg["sweep"]["n"]:
        if math.isqrt(n) ** 2 != n:
            raise ValueError(f"config sweep.n: {n} is not a perfect square")
    for scene in cfg["sweep"]["scenes"]:
        if scene not in cfg["scenes"]:
            raise ValueError(f"config scenes.{scene}: missing (t_end, t_out)")
        times = cfg["scenes"][scene]
        late = [t for t in times["t_out"] if t > times["t_end"]]
        if late:
            raise ValueError(f"config scenes.{scene}.t_out: {late} beyond t_end = {times['t_end']}")
    for group, values in cfg["params"].items():
        for key, value in (values or {}).items():
            if key in ("t_end", "t_out", "dt", "dt_mode", "threads", "poisson_solver"):
                raise ValueError(f"config params.{group}.{key}: set it at the top level")
            try:
                convert(key, value)
            except ParameterError as err:
                raise ValueError(f"config params.{group}.{key}: {err}") from None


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
