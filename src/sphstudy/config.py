"""Validation of the study configuration (config.yaml) for the Snakefile: the JSON schema
(workflow/schemas/config.schema.yaml, through snakemake.utils.validate) and what a schema
cannot say. Every failure is one line naming the key."""

import jsonschema
import yaml

from .params import ParameterError, convert, particle_side

TOP_LEVEL_ONLY = ("t_end", "t_out", "dt", "dt_mode", "threads", "poisson_solver")


def schema_error(cfg, schema_path):
    """The most relevant schema violation as 'key.path: message', or None."""
    with open(schema_path) as fh:
        schema = yaml.safe_load(fh)
    err = jsonschema.exceptions.best_match(
        jsonschema.Draft202012Validator(schema).iter_errors(cfg))
    if err is None:
        return None
    where = ".".join(str(p) for p in err.absolute_path) or "(top level)"
    return f"{where}: {err.message}"


def semantic_error(cfg):
    """Checks beyond the schema (cfg already schema-valid), as one line, or None."""
    for n in cfg["sweep"]["n"]:
        try:
            particle_side(n)
        except ParameterError as err:
            return f"sweep.n: {err}"
    if "reference" in cfg:
        from .fdcavity import check_cells
        try:
            check_cells(cfg["reference"]["cells"])
        except ValueError as err:
            return f"reference.cells: {err}"
    for scene in cfg["sweep"]["scenes"]:
        if scene not in cfg["scenes"]:
            return f"scenes.{scene}: missing (t_end, t_out)"
        times = cfg["scenes"][scene]
        late = [t for t in times["t_out"] if t > times["t_end"]]
        if late:
            return f"scenes.{scene}.t_out: {late} beyond t_end = {times['t_end']}"
    for group, values in cfg["params"].items():
        for key, value in (values or {}).items():
            if key in TOP_LEVEL_ONLY:
                return f"params.{group}.{key}: set it at the top level"
            try:
                convert(key, value)
            except ParameterError as err:
                return f"params.{group}.{key}: {err}"
    for name, values in (cfg.get("variants") or {}).items():
        for key, value in (values or {}).items():
            try:
                convert(key, value)
            except ParameterError as err:
                return f"variants.{name}.{key}: {err}"
    from .campaigns import campaign_runs
    for campaign in cfg.get("campaigns") or {}:
        try:
            campaign_runs(cfg, campaign)
        except ParameterError as err:
            return str(err)
    return None


def error(cfg, schema_path):
    """The first problem with cfg, or None."""
    return schema_error(cfg, schema_path) or semantic_error(cfg)
